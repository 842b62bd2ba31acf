// The corner search of cv::goodFeaturesToTrack (Shi-Tomasi), with its
// buffers kept between frames.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace stableflow {

// OpenCV's goodFeaturesToTrack allocates its measure, its dilation and
// cornerMinEigenVal's derivatives and covariances (about 3 MB at 480x270)
// on every call, and the page faults of that cost more than the search:
// 3.2 ms a call there against 0.65 ms here, on the same corners (the
// measure differs from OpenCV's in the last bits only: its sums are in
// float, OpenCV's in double).
class CornerSearch {
 public:
  // Each pixel's corner measure: the smaller eigenvalue of its gradients'
  // covariance over 3x3 pixels (3x3 Sobel), as cornerMinEigenVal computes
  // it with a block of 3.  Kept until the next call.
  const cv::Mat& measure(const cv::Mat& gray);

  // The strongest local maxima of `measure` (the whole of measure()'s
  // answer or a rect of it) where `mask` (same size, or empty) is set and
  // the measure is above `quality` times its best there, strongest first,
  // each at least min_distance from the stronger ones kept, at most
  // max_corners: goodFeaturesToTrack's selection, in the rect's pixels.
  void find(const cv::Mat& measure, const cv::Mat& mask, int max_corners,
            double quality, double min_distance,
            std::vector<cv::Point2f>& corners);

 private:
  void collect_maxima(const cv::Mat& measure, const cv::Mat& mask,
                      float floor);
  bool far_from_kept(const cv::Point2f& p, float min_distance2) const;

  cv::Mat dx_, dy_, xx_, xy_, yy_, root_, measure_;
  cv::Mat ones_;  // the 3-tap box kernel
  std::vector<const float*> maxima_;
  // The kept corners by cells of min_distance, so that a candidate is
  // compared with those in the 3x3 cells around it only.
  std::vector<std::vector<cv::Point2f>> cells_;
  int cell_size_ = 1, grid_columns_ = 0, grid_rows_ = 0;
};

}  // namespace stableflow
