// Applies a correction to the planes of a frame.
#pragma once

#include <vector>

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

// The share of the output that `forward` leaves uncovered in a plane of
// `size`.
double uncovered_share(const cv::Matx23d& forward, const cv::Size& size);

// BorderMode::kFill's warp: the pixels a correction uncovers keep what the
// previous output frame showed there.  The output is steady, so that is
// about the same place in the scene, a frame old; it is stale where
// something moves at the edge, which is why the zoom still covers all it
// can (kFillZoomCeiling).  Without a previous frame (the first, after a
// restart, another size) the edge is replicated instead.
class PreviousFrameFill {
 public:
  // Warps src into dst, plane `plane` of the frame; `restart` (a scene
  // cut, a gap in the stream) forgets what the plane showed before.
  void warp(size_t plane, const cv::Mat& src, cv::Mat& dst,
            const cv::Matx23d& forward, bool restart);
  void reset() { previous_.clear(); }

 private:
  std::vector<cv::Mat> previous_;  // the last output, per plane
};

}  // namespace stableflow
