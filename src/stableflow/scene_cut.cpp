#include "scene_cut.h"

#include <opencv2/imgproc.hpp>

namespace stableflow {

namespace {

constexpr int kBins = 32;

// The histogram as fractions of the pixels, so that the analysis size (which
// may change with analysis-width) does not matter.
void normalised_histogram(const cv::Mat& gray, cv::Mat& histogram) {
  const int channels[] = {0};
  const int bins[] = {kBins};
  const float range[] = {0, 256};
  const float* ranges[] = {range};
  cv::calcHist(&gray, 1, channels, cv::Mat(), histogram, 1, bins, ranges);
  histogram /= static_cast<double>(gray.total());
}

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
