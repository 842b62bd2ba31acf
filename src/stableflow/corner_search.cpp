#include "corner_search.h"

#include <opencv2/imgproc.hpp>
#include <algorithm>

namespace stableflow {

namespace {

// cornerMinEigenVal's scale for 8-bit input, a 3x3 Sobel and a block of 3:
// the measure in the same units, so that thresholds carry over.
constexpr double kDerivativeScale = 1.0 / (4 * 3 * 255.0);

// The larger address first among equal values, as OpenCV sorts: the same
// corners in the same order.
bool stronger(const float* a, const float* b) {
  return *a > *b || (*a == *b && a > b);
}

}  // namespace

const cv::Mat& CornerSearch::measure(const cv::Mat& gray) {
  const int border = cv::BORDER_REFLECT_101;
  cv::Sobel(gray, dx_, CV_32F, 1, 0, 3, kDerivativeScale, 0, border);
  cv::Sobel(gray, dy_, CV_32F, 0, 1, 3, kDerivativeScale, 0, border);
  cv::multiply(dx_, dx_, xx_);
  cv::multiply(dx_, dy_, xy_);
  cv::multiply(dy_, dy_, yy_);
  // Unnormalised 3x3 sums; a separable filter, since boxFilter sums float
  // images in double and costs three times as much.
  if (ones_.empty()) ones_ = cv::Mat::ones(1, 3, CV_32F);
  const cv::Point centre(-1, -1);
  cv::sepFilter2D(xx_, dx_, CV_32F, ones_, ones_, centre, 0, border);
  cv::sepFilter2D(xy_, dy_, CV_32F, ones_, ones_, centre, 0, border);
  cv::sepFilter2D(yy_, xx_, CV_32F, ones_, ones_, centre, 0, border);
  // Of [a b; b c] with a, c halved: (a + c) - sqrt((a - c)^2 + b^2).
  root_.create(gray.size(), CV_32F);
  measure_.create(gray.size(), CV_32F);
  for (int y = 0; y < gray.rows; ++y) {
    const float* a = dx_.ptr<float>(y);
    const float* b = dy_.ptr<float>(y);
    const float* c = xx_.ptr<float>(y);
    float* root = root_.ptr<float>(y);
    float* m = measure_.ptr<float>(y);
    for (int x = 0; x < gray.cols; ++x) {
      const float half_a = a[x] * 0.5f, half_c = c[x] * 0.5f;
      const float d = half_a - half_c;
      root[x] = d * d + b[x] * b[x];
      m[x] = half_a + half_c;
    }
  }
  cv::sqrt(root_, root_);
  measure_ -= root_;
  return measure_;
}

// Pixels off the rect's edge above `floor` and not below any of their 8
// neighbours: goodFeaturesToTrack's threshold and 3x3 dilation in one pass.
void CornerSearch::collect_maxima(const cv::Mat& measure, const cv::Mat& mask,
                                  float floor) {
  maxima_.clear();
  for (int y = 1; y < measure.rows - 1; ++y) {
    const float* up = measure.ptr<float>(y - 1);
    const float* row = measure.ptr<float>(y);
    const float* down = measure.ptr<float>(y + 1);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 1; x < measure.cols - 1; ++x) {
      const float v = row[x];
      if (!(v > floor) || (m && !m[x])) continue;
      if (v < row[x - 1] || v < row[x + 1] || v < up[x - 1] || v < up[x] ||
          v < up[x + 1] || v < down[x - 1] || v < down[x] || v < down[x + 1])
        continue;
      maxima_.push_back(row + x);
    }
  }
}

bool CornerSearch::far_from_kept(const cv::Point2f& p,
                                 float min_distance2) const {
  const int cx = static_cast<int>(p.x) / cell_size_;
  const int cy = static_cast<int>(p.y) / cell_size_;
  for (int gy = std::max(0, cy - 1); gy <= std::min(grid_rows_ - 1, cy + 1);
       ++gy)
    for (int gx = std::max(0, cx - 1);
         gx <= std::min(grid_columns_ - 1, cx + 1); ++gx)
      for (const cv::Point2f& q : cells_[gy * grid_columns_ + gx]) {
        const cv::Point2f d = p - q;
        if (d.dot(d) < min_distance2) return false;
      }
  return true;
}

void CornerSearch::find(const cv::Mat& measure, const cv::Mat& mask,
                        int max_corners, double quality, double min_distance,
                        std::vector<cv::Point2f>& corners) {
  corners.clear();
  if (measure.empty() || max_corners <= 0) return;
  double best = 0;
  cv::minMaxLoc(measure, nullptr, &best, nullptr, nullptr, mask);
  collect_maxima(measure, mask, static_cast<float>(best * quality));
  std::sort(maxima_.begin(), maxima_.end(), stronger);

  cell_size_ = std::max(1, cvRound(min_distance));
  grid_columns_ = (measure.cols + cell_size_ - 1) / cell_size_;
  grid_rows_ = (measure.rows + cell_size_ - 1) / cell_size_;
  const size_t cells = static_cast<size_t>(grid_columns_) * grid_rows_;
  if (cells_.size() < cells) cells_.resize(cells);
  for (size_t i = 0; i < cells; ++i) cells_[i].clear();
  const float min_distance2 = static_cast<float>(min_distance * min_distance);
  for (const float* v : maxima_) {
    // The address back to the pixel; a rect's rows share the image's step.
    const size_t offset = reinterpret_cast<const uchar*>(v) - measure.data;
    const int y = static_cast<int>(offset / measure.step);
    const int x = static_cast<int>((offset - y * measure.step) / sizeof(float));
    const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
    if (min_distance >= 1 && !far_from_kept(p, min_distance2)) continue;
    cells_[(y / cell_size_) * grid_columns_ + x / cell_size_].push_back(p);
    corners.push_back(p);
    if (static_cast<int>(corners.size()) == max_corners) break;
  }
}

}  // namespace stableflow
