#include "scene_cut.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cstdint>

namespace stableflow {

namespace {

constexpr int kBins = 32;

}  // namespace

// The histogram as fractions of the pixels, so that the analysis size (which
// may change with analysis-width) does not matter.  Counted into four
// histograms, a pixel each in turn, and summed: where a picture has large
// even areas (sky, a wall, test bars) consecutive pixels fall in the same
// bin, and one counter would wait on its own last increment at every pixel.
// The detector's update at 480x270 went from 0.26 ms a frame to 0.09 on
// SMPTE bars and from 0.18 to 0.10-0.13 on the dashcam clip with this in
// place of cv::calcHist.  The bins are calcHist's over [0, 256): a level's
// top 5 bits.
void normalised_histogram(const cv::Mat& gray, cv::Mat& histogram) {
  std::array<std::array<std::uint32_t, kBins>, 4> counts{};
  constexpr int kShift = 3;  // 256 levels / 32 bins
  for (int y = 0; y < gray.rows; ++y) {
    const std::uint8_t* p = gray.ptr<std::uint8_t>(y);
    int x = 0;
    for (; x + 4 <= gray.cols; x += 4) {
      ++counts[0][p[x] >> kShift];
      ++counts[1][p[x + 1] >> kShift];
      ++counts[2][p[x + 2] >> kShift];
      ++counts[3][p[x + 3] >> kShift];
    }
    for (; x < gray.cols; ++x) ++counts[0][p[x] >> kShift];
  }
  histogram.create(kBins, 1, CV_32F);
  const double total = std::max<double>(1.0, static_cast<double>(gray.total()));
  for (int b = 0; b < kBins; ++b)
    histogram.at<float>(b) = static_cast<float>(
        (counts[0][b] + counts[1][b] + counts[2][b] + counts[3][b]) / total);
}

namespace {

bool is_flat(const cv::Mat& gray) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray, mean, stddev);
  return stddev[0] < SceneCutDetector::kFlatStdDev;
}

}  // namespace

bool SceneCutDetector::update(const cv::Mat& gray, bool tracked) {
  if (gray.empty() || gray.type() != CV_8UC1 || is_flat(gray)) return false;
  normalised_histogram(gray, histogram_);
  const bool cut = !tracked && !reference_.empty() &&
                   cv::norm(histogram_, reference_, cv::NORM_L1) > kCutDistance;
  histogram_.copyTo(reference_);
  return cut;
}

}  // namespace stableflow
