#include "border.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr double kPi = 3.14159265358979323846;

double soft_bound(double value, double limit) {
  if (!std::isfinite(value)) return 0.0;
  if (limit <= 0.0) return 0.0;
  const double knee = 0.5 * limit;
  const double a = std::fabs(value);
  if (a <= knee) return value;
  // tanh has slope 1 at 0: the curve is smooth at the knee and never
  // reaches the limit.
  const double bent = knee + (limit - knee) * std::tanh((a - knee) / (limit - knee));
  return std::copysign(bent, value);
}

}  // namespace

CorrectionLimits correction_limits(int width, int height, double max_shift,
                                   double max_angle_degrees,
                                   MotionModel model) {
  CorrectionLimits l;
  if (max_shift < 1.0) {
    l.shift_x = max_shift * width;
    l.shift_y = max_shift * height;
  } else {
    l.shift_x = std::min(max_shift, 0.45 * width);
    l.shift_y = std::min(max_shift, 0.45 * height);
  }
  l.angle = model == MotionModel::kTranslation
                ? 0.0
                : (max_angle_degrees < 0.0 ? kPhysicsMaxAngle
                                           : max_angle_degrees) *
                      kPi / 180.0;
  l.log_scale = model == MotionModel::kSimilarity
                    ? std::log1p(std::min(l.shift_x / width, 0.2))
                    : 0.0;
  return l;
}

Similarity bound_correction(const Similarity& c, const CorrectionLimits& l) {
  return {soft_bound(c.dx, l.shift_x), soft_bound(c.dy, l.shift_y),
          soft_bound(c.angle, l.angle), soft_bound(c.log_scale, l.log_scale)};
}

double crop_zoom(const CorrectionLimits& l, int width, int height) {
  // The warp is q - c = z (s R (p - c) + d): correct, then zoom about the
  // centre c.  Pull an output corner back to the input and ask that it stays
  // inside: per axis, e.g. x,
  //   [ (hw cos a + hh sin a) / z + Lx cos a + Ly sin a ] / s <= hw,
  // with the worst s = exp(-Ls).  Solve each axis for z.
  const double hw = 0.5 * width, hh = 0.5 * height;
  const double ca = std::cos(l.angle), sa = std::sin(std::fabs(l.angle));
  const double shrink = std::exp(-l.log_scale);
  const double room_x =
      std::max(hw * shrink - l.shift_x * ca - l.shift_y * sa, 0.05 * hw);
  const double room_y =
      std::max(hh * shrink - l.shift_x * sa - l.shift_y * ca, 0.05 * hh);
  const double zx = (hw * ca + hh * sa) / room_x;
  const double zy = (hw * sa + hh * ca) / room_y;
  return std::max({1.0, zx, zy});
}

}  // namespace stableflow

namespace stableflow {

double needed_zoom(const Similarity& c, int width, int height,
                   double ceiling) {
  // With q - m = z (L (p - m) + d), L = s R, an output point q comes from
  // p - m = L^-1 (q - m) / z - L^-1 d.  Each output corner must come from
  // inside the frame, |p - m| <= (hw, hh) per axis; each bound is linear in
  // 1 / z, so each gives a lower bound on z.
  const double hw = 0.5 * width, hh = 0.5 * height;
  const double inv_s = std::exp(-c.log_scale);
  const double ca = std::cos(c.angle) * inv_s, sa = std::sin(c.angle) * inv_s;
  // L^-1 = (1/s) R(-angle).
  auto unrotate = [&](double x, double y, double& ox, double& oy) {
    ox = ca * x + sa * y;
    oy = -sa * x + ca * y;
  };
  double bx, by;
  unrotate(c.dx, c.dy, bx, by);
  bx = -bx;
  by = -by;
  double zoom = 1.0;
  auto require = [&](double a, double b, double half) {
    if (a == 0.0) {
      if (std::fabs(b) > half) zoom = ceiling;
      return;
    }
    const double room = a > 0.0 ? half - b : half + b;
    zoom = room > 0.0 ? std::max(zoom, std::fabs(a) / room) : ceiling;
  };
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      double ax, ay;
      unrotate(sx * hw, sy * hh, ax, ay);
      require(ax, bx, hw);
      require(ay, by, hh);
    }
  }
  if (!std::isfinite(zoom)) return ceiling;
  return std::min(zoom, std::max(ceiling, 1.0));
}

double AdaptiveZoom::next(const double* needs, size_t count) {
  if (count == 0) return zoom_;
  double rise = needs[0];
  double largest_need = needs[0];
  for (size_t j = 0; j < count; ++j) {
    largest_need = std::max(largest_need, needs[j]);
    // A straight line from here that reaches needs[j] j frames from now.
    if (needs[j] > zoom_)
      rise = std::max(rise, zoom_ + (needs[j] - zoom_) / (j + 1.0));
  }
  if (largest_need > zoom_) {
    zoom_ = rise;
  } else {
    const double alpha = 1.0 - std::exp(-1.0 / std::max(release_frames_, 1.0));
    zoom_ -= (zoom_ - largest_need) * alpha;
  }
  zoom_ = std::max(zoom_, 1.0);
  return zoom_;
}

}  // namespace stableflow
