// Area averaging of a one-channel 8-bit image by a factor between 1 and 2.
//
// OpenCV's INTER_AREA runs a general kernel at any ratio but an exact
// halving; this one, made for factors under 2, takes 0.13-0.33 ms a frame
// off a 2.6 ms motion estimate at 640x360 (docs/benchmarks.md). At such a
// factor each output pixel covers at most three source pixels a
// side, so the weights are a small table made once per size, and the two
// passes are short fixed-point sums, the vertical one over whole rows.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace stableflow {

class AreaShrinker {
 public:
  // True where shrink() applies: one 8-bit channel, at least kMaxTaps
  // pixels a side, and the target at most as large as the source and over
  // half of it on both axes.
  static bool handles(const cv::Mat& src, cv::Size size);

  // dst (reallocated only when its size or type changes) gets src averaged
  // over the area each of its pixels covers, as INTER_AREA does: each
  // output pixel the mean of the source over its footprint, weighted by
  // the overlap, rounded to the nearest level.
  void shrink(const cv::Mat& src, cv::Mat& dst, cv::Size size);

  static constexpr int kMaxTaps = 3;

 private:
  // Per output pixel along one axis: its first source pixel and the
  // weights of the kMaxTaps from there (Q14: they sum to 1 << 14).
  struct Axis {
    std::vector<int> first;
    std::vector<std::int32_t> weight;  // kMaxTaps a pixel
  };
  static void build(int source, int target, Axis& axis);

  cv::Size source_size_, target_size_;
  Axis x_, y_;
  // The horizontal pass of every source row, in Q8.
  std::vector<std::uint16_t> rows_;
};

}  // namespace stableflow
