#include "area_resize.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr int kWeightBits = 14;  // Q14 weights
constexpr int kRowShift = 6;     // the horizontal pass kept in Q8

}  // namespace

bool AreaShrinker::handles(const cv::Mat& src, cv::Size size) {
  return src.type() == CV_8UC1 && src.cols >= kMaxTaps &&
         src.rows >= kMaxTaps && size.width > 0 && size.height > 0 &&
         size.width <= src.cols && size.height <= src.rows &&
         2 * size.width > src.cols && 2 * size.height > src.rows;
}

void AreaShrinker::build(int source, int target, Axis& axis) {
  const double scale = static_cast<double>(source) / target;
  axis.first.assign(target, 0);
  axis.weight.assign(static_cast<size_t>(target) * kMaxTaps, 0);
  for (int i = 0; i < target; ++i) {
    // The footprint [begin, end) in source pixels, and each pixel's share:
    // under 2 pixels long, so it touches at most three.
    const double begin = i * scale, end = std::min((i + 1) * scale, double(source));
    const int first = std::min(static_cast<int>(std::floor(begin)), source - 1);
    axis.first[i] = first;
    std::int32_t* w = &axis.weight[static_cast<size_t>(i) * kMaxTaps];
    std::int32_t sum = 0;
    int last = 0;
    for (int k = 0; k < kMaxTaps && first + k < source; ++k) {
      const double overlap =
          std::min(end, first + k + 1.0) - std::max(begin, double(first + k));
      if (overlap <= 0.0) break;
      w[k] = static_cast<std::int32_t>(
          std::lround(overlap / (end - begin) * (1 << kWeightBits)));
      sum += w[k];
      last = k;
    }
    w[last] += (1 << kWeightBits) - sum;  // rounding: the weights sum to 1
    // The last pixels' taps moved back inside the source (zero weights in
    // front), so that every pixel reads three without a test.
    const int over = first + kMaxTaps - source;
    if (over > 0 && first >= over) {
      for (int k = kMaxTaps - 1; k >= over; --k) w[k] = w[k - over];
      for (int k = 0; k < over; ++k) w[k] = 0;
      axis.first[i] = first - over;
    }
  }
}

void AreaShrinker::shrink(const cv::Mat& src, cv::Mat& dst, cv::Size size) {
  CV_Assert(handles(src, size));
  if (src.size() != source_size_ || size != target_size_) {
    build(src.cols, size.width, x_);
    build(src.rows, size.height, y_);
    source_size_ = src.size();
    target_size_ = size;
  }
  // Horizontal: each source row to `width` sums of three pixels, kept in
  // Q8 for every row (the taps are inside the row: see build()).
  const int width = size.width;
  rows_.resize(static_cast<size_t>(src.rows) * width);
  for (int r = 0; r < src.rows; ++r) {
    const std::uint8_t* in = src.ptr<std::uint8_t>(r);
    std::uint16_t* out = &rows_[static_cast<size_t>(r) * width];
    for (int x = 0; x < width; ++x) {
      const std::uint8_t* p = in + x_.first[x];
      const std::int32_t* w = &x_.weight[static_cast<size_t>(x) * kMaxTaps];
      const std::int32_t sum = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
      out[x] = static_cast<std::uint16_t>(
          (sum + (1 << (kRowShift - 1))) >> kRowShift);
    }
  }
  // Vertical: each output row from three of those rows, whole rows at a
  // time (the compiler vectorises the inner loop).
  dst.create(size, CV_8UC1);
  constexpr int kShift = kWeightBits + kWeightBits - kRowShift;
  for (int y = 0; y < size.height; ++y) {
    const std::int32_t* w = &y_.weight[static_cast<size_t>(y) * kMaxTaps];
    const std::uint16_t* a = &rows_[static_cast<size_t>(y_.first[y]) * width];
    const std::uint16_t* b = a + width;
    const std::uint16_t* c = b + width;
    const std::int32_t wa = w[0], wb = w[1], wc = w[2];
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const std::int32_t sum = wa * a[x] + wb * b[x] + wc * c[x];
      // Half to even, as OpenCV rounds: at 4/3 the weights are quarters,
      // the sums exact, and a tie rounded up every time would brighten
      // the image by a twentieth of a level.
      const std::int32_t odd = (sum >> kShift) & 1;
      out[x] = static_cast<std::uint8_t>(
          (sum + (1 << (kShift - 1)) - 1 + odd) >> kShift);
    }
  }
}

}  // namespace stableflow
