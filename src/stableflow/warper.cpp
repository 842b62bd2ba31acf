#include "warper.h"

#include <opencv2/imgproc.hpp>
#include <cmath>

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
  const int border =
      mode == BorderMode::kBlack ? cv::BORDER_CONSTANT : cv::BORDER_REPLICATE;
  cv::warpAffine(src, dst, cv::Mat(forward), dst.size(), cv::INTER_LINEAR,
                 border, fill);
}

}  // namespace stableflow
