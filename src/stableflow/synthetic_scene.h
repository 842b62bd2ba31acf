// Synthetic scenes with known camera motion, for tests and measurements.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "types.h"

namespace stableflow {

// A deterministic textured gray image: smoothed noise at two scales plus
// a few solid shapes, rich in corners at every analysis width.
cv::Mat make_texture(const cv::Size& size, std::uint64_t seed);

// Renders the view of a camera over `scene`: the frame (frame_size) shows the
// scene around its centre moved by `camera` (the scene content appears
// displaced by camera.dx, camera.dy and rotated by camera.angle about the
// frame centre).
void render_view(const cv::Mat& scene, const Similarity& camera,
                 const cv::Size& frame_size, cv::Mat& frame);

// The similarity that applies `first`, then `second` (both about the frame
// centre): the content's net displacement.
Similarity compose(const Similarity& first, const Similarity& second);

}  // namespace stableflow
