// Scene cuts: a frame that shows another picture than the one before it.
#pragma once

#include <cstddef>
#include <utility>

#include <opencv2/core.hpp>

namespace stableflow {

// A cut is declared when the tracker could not follow a frame and the
// frame's gray-level histogram is far from that of the last frame with any
// contrast.  Both are needed: tracking alone also fails on blur or on a jump
// within one scene (where resetting the path would show as a jump), and the
// histogram alone ignores how the scene moved.  Flat frames (black, white,
// one grey) are never cuts and are never compared against: after a fade to
// black the next picture is compared with the one before the black.
class SceneCutDetector {
 public:
  // L1 distance between normalised 32-bin histograms (0..2) above which two
  // pictures are different scenes.  Views of one textured scene shaken by
  // tens of pixels stay under 0.02; different scenes and a cut to noise are
  // at 0.19 and 1.2 (see docs/algorithm.md).
  static constexpr double kCutDistance = 0.1;
  // Standard deviation of the gray levels below which a frame is flat.
  static constexpr double kFlatStdDev = 2.0;

  // Looks at the next analysis image; `tracked` says whether its motion from
  // the previous frame was found.  Returns whether it starts a new scene.
  bool update(const cv::Mat& gray, bool tracked);
  void reset() { reference_ = cv::Mat(); }

 private:
  cv::Mat reference_;  // histogram of the last frame with contrast
  cv::Mat histogram_;
};

// The 32-bin gray-level histogram of an 8-bit one-channel image (bins of 8
// levels, as cv::calcHist's over [0, 256)), as fractions of its pixels: a
// 32 x 1 float matrix.  What the detector compares; exposed for tests.
void normalised_histogram(const cv::Mat& gray, cv::Mat& histogram);

// The span [first, end) of entries 0 .. count - 1 that lies in the same
// scene as `position`: `is_cut(i)` says that entry i starts a scene.
template <typename IsCut>
std::pair<size_t, size_t> scene_span(size_t count, size_t position,
                                     IsCut is_cut) {
  size_t first = position;
  while (first > 0 && !is_cut(first)) --first;
  size_t end = position + 1;
  while (end < count && !is_cut(end)) ++end;
  return {first, end};
}

}  // namespace stableflow
