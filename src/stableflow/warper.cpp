#include "warper.h"

#include "fast_warp.h"

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace stableflow {

cv::Matx23d plane_warp_matrix(const Similarity& c, double zoom,
                              const cv::Size& frame_size,
                              const cv::Size& plane_size) {
  const double fx = static_cast<double>(plane_size.width) / frame_size.width;
  const double fy = static_cast<double>(plane_size.height) / frame_size.height;
  const double s = std::exp(c.log_scale) * zoom;
  const double ca = std::cos(c.angle) * s, sa = std::sin(c.angle) * s;
  // A = diag(fx, fy) * s R * diag(1/fx, 1/fy): rotation seen in the plane's
  // (possibly anisotropic) pixel grid.
  const double a00 = ca, a01 = -sa * fx / fy;
  const double a10 = sa * fy / fx, a11 = ca;
  const double cx = (plane_size.width - 1) * 0.5;
  const double cy = (plane_size.height - 1) * 0.5;
  const double tx = zoom * c.dx * fx, ty = zoom * c.dy * fy;
  return {a00, a01, cx - a00 * cx - a01 * cy + tx,
          a10, a11, cy - a10 * cx - a11 * cy + ty};
}

bool is_identity(const cv::Matx23d& m) {
  const double eps = 1e-9;
  return std::fabs(m(0, 0) - 1) < eps && std::fabs(m(1, 1) - 1) < eps &&
         std::fabs(m(0, 1)) < eps && std::fabs(m(1, 0)) < eps &&
         std::fabs(m(0, 2)) < 1e-6 && std::fabs(m(1, 2)) < 1e-6;
}

void warp_plane(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& forward,
                BorderMode mode, const cv::Scalar& fill) {
  if (is_identity(forward)) {
    src.copyTo(dst);
    return;
  }
  // Crop also replicates: its zoom keeps the edge out of view, and
  // replication hides the last fraction of a pixel that rounding can expose.
  const bool replicate = mode != BorderMode::kBlack;
  // Planes of 8-bit samples (I420, NV12's luma) under a stabilizer's
  // correction take the fast warp, which gives warpAffine's output without
  // its map; other layouts and maps keep OpenCV.
  if (fast_warp_supported(src, dst, forward) &&
      fast_warp_is_faster(src, forward)) {
    fast_warp(src, dst, forward, replicate, cv::saturate_cast<uchar>(fill[0]));
    return;
  }
  const int border = replicate ? cv::BORDER_REPLICATE : cv::BORDER_CONSTANT;
  cv::warpAffine(src, dst, cv::Mat(forward), dst.size(), cv::INTER_LINEAR,
                 border, fill);
}

namespace {

// A pixel counts as covered when its source, under the inverse map, lies
// within half a pixel of the input's pixel centres: there the replicated
// edge is the input itself.  The one criterion of uncovered_share and of
// fill.
bool source_inside(const cv::Matx23d& inverse, double x, double y,
                   const cv::Size& input) {
  const double sx = inverse(0, 0) * x + inverse(0, 1) * y + inverse(0, 2);
  const double sy = inverse(1, 0) * x + inverse(1, 1) * y + inverse(1, 2);
  return sx >= -0.5 && sx <= input.width - 0.5 && sy >= -0.5 &&
         sy <= input.height - 0.5;
}

// Whether every pixel of an output of `size` is covered: its four corners
// are (the map is affine).
bool covers(const cv::Matx23d& inverse, const cv::Size& size) {
  const double w = size.width - 1.0, h = size.height - 1.0;
  return source_inside(inverse, 0, 0, size) && source_inside(inverse, w, 0, size) &&
         source_inside(inverse, 0, h, size) && source_inside(inverse, w, h, size);
}

cv::Matx23d inverse_of(const cv::Matx23d& forward) {
  cv::Matx23d inverse;
  cv::invertAffineTransform(forward, inverse);
  return inverse;
}

// The part of `polygon` (convex, in order) on the side of the line
// a x + b y <= c (Sutherland-Hodgman, one edge).
std::vector<cv::Point2d> clip(const std::vector<cv::Point2d>& polygon, double a,
                              double b, double c) {
  std::vector<cv::Point2d> out;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const cv::Point2d& p = polygon[i];
    const cv::Point2d& q = polygon[(i + 1) % polygon.size()];
    const double fp = a * p.x + b * p.y - c, fq = a * q.x + b * q.y - c;
    if (fp <= 0) out.push_back(p);
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0))
      out.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return out;
}

double area(const std::vector<cv::Point2d>& polygon) {
  double twice = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const cv::Point2d& p = polygon[i];
    const cv::Point2d& q = polygon[(i + 1) % polygon.size()];
    twice += p.x * q.y - q.x * p.y;
  }
  return 0.5 * std::fabs(twice);
}

}  // namespace

double uncovered_share(const cv::Matx23d& forward, const cv::Size& size) {
  if (size.width <= 0 || size.height <= 0) return 0.0;
  if (is_identity(forward) || covers(inverse_of(forward), size)) return 0.0;
  // The input's outline (pixel areas reach half a pixel past the centres)
  // mapped into the output, clipped to the output's outline: the covered
  // area, exact for an affine map.
  const double w = size.width - 0.5, h = size.height - 0.5;
  std::vector<cv::Point2d> polygon;
  for (const cv::Point2d p : {cv::Point2d(-0.5, -0.5), cv::Point2d(w, -0.5),
                              cv::Point2d(w, h), cv::Point2d(-0.5, h)})
    polygon.emplace_back(
        forward(0, 0) * p.x + forward(0, 1) * p.y + forward(0, 2),
        forward(1, 0) * p.x + forward(1, 1) * p.y + forward(1, 2));
  polygon = clip(polygon, -1, 0, 0.5);  // x >= -0.5
  polygon = clip(polygon, 1, 0, w);     // x <= w
  polygon = clip(polygon, 0, -1, 0.5);  // y >= -0.5
  polygon = clip(polygon, 0, 1, h);     // y <= h
  const double covered = area(polygon);
  if (!std::isfinite(covered)) return 1.0;
  return std::clamp(1.0 - covered / (static_cast<double>(size.width) * size.height),
                    0.0, 1.0);
}

namespace {

// On output row y, the columns [first, last] that are covered (as
// source_inside says, solved for x); first > last when there are none.
void covered_columns(const cv::Matx23d& inverse, int y, const cv::Size& input,
                     int width, int& first, int& last) {
  double lo = -0.5, hi = width - 0.5;  // in output x, narrowed below
  // Each source coordinate s = a x + b (a, b for this row) within
  // [-0.5, side - 0.5] bounds x on one side or both.
  auto narrow = [&](double a, double b, double side) {
    const double from = -0.5 - b, to = side - 0.5 - b;
    if (std::fabs(a) < 1e-12) {
      if (from > 0.0 || to < 0.0) hi = lo - 1.0;  // the whole row is out
      return;
    }
    const double x0 = from / a, x1 = to / a;
    lo = std::max(lo, std::min(x0, x1));
    hi = std::min(hi, std::max(x0, x1));
  };
  narrow(inverse(0, 0), inverse(0, 1) * y + inverse(0, 2), input.width);
  narrow(inverse(1, 0), inverse(1, 1) * y + inverse(1, 2), input.height);
  first = static_cast<int>(std::ceil(lo));
  last = static_cast<int>(std::floor(hi));
  first = std::max(first, 0);
  last = std::min(last, width - 1);
}

}  // namespace

void PreviousFrameFill::warp(size_t plane, const cv::Mat& src, cv::Mat& dst,
                             const cv::Matx23d& forward, bool restart) {
  if (previous_.size() <= plane) previous_.resize(plane + 1);
  // Each plane forgets its own past only: the others of this frame may
  // have been warped already.
  if (restart) previous_[plane].release();
  cv::Mat& previous = previous_[plane];
  const bool have_previous = previous.size() == dst.size() &&
                             previous.type() == dst.type();
  // The warp of `zoom`, edge replicated; then, where the input does not
  // reach, the previous output's pixels, copied row by row (the covered
  // part of a row is one interval: the map is affine).
  warp_plane(src, dst, forward, BorderMode::kReplicate, cv::Scalar());
  const cv::Matx23d inverse = inverse_of(forward);
  if (have_previous && !covers(inverse, src.size())) {
    const size_t pixel = dst.elemSize();
    for (int y = 0; y < dst.rows; ++y) {
      int first, last;
      covered_columns(inverse, y, src.size(), dst.cols, first, last);
      unsigned char* out = dst.ptr(y);
      const unsigned char* old = previous.ptr(y);
      if (first > last) {
        std::memcpy(out, old, dst.cols * pixel);
        continue;
      }
      if (first > 0) std::memcpy(out, old, first * pixel);
      if (last < dst.cols - 1)
        std::memcpy(out + (last + 1) * pixel, old + (last + 1) * pixel,
                    (dst.cols - 1 - last) * pixel);
    }
  }
  dst.copyTo(previous);
}

}  // namespace stableflow
