// Applies a correction to the planes of a frame.
#pragma once

#include <opencv2/core.hpp>

#include "types.h"

namespace stableflow {

// The forward map (input pixel -> output pixel) of a plane of plane_size
// inside a frame of frame_size: q - c = zoom (s R (p - c) + d), with the
// transform conjugated by the plane's subsampling so that chroma planes move
// with the luma.
cv::Matx23d plane_warp_matrix(const Similarity& correction, double zoom,
                              const cv::Size& frame_size,
                              const cv::Size& plane_size);

bool is_identity(const cv::Matx23d& m);

// Warps src into dst (same size and type, distinct memory).  `fill` is the
// value of uncovered pixels with BorderMode::kBlack, per channel (black is 16
// and 128 in YUV, 0 in RGB).  An identity transform is a plain copy, so a
// frame that needs no correction comes out bit-exact.
void warp_plane(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& forward,
                BorderMode mode, const cv::Scalar& fill);

}  // namespace stableflow
