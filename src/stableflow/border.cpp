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
                : max_angle_degrees * kPi / 180.0;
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
