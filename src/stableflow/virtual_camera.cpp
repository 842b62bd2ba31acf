#include "virtual_camera.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

// The follower takes over between these multiples of the shake RMS.  Below
// the first, the two springs differ only by how they smooth the shake (on
// hand shake their difference stays under it); measured in
// tools/filter-study: a lower start passes more of the follower's shake on
// a still camera, a higher one lets the pan's lag build up first.
constexpr double kFollowStart = 0.3;
constexpr double kFollowFull = 0.9;

// The gap between the springs is judged where they will be this long
// after, in seconds, at their present velocities (see VirtualCamera).
// Measured in stableflow-synthetic-eval: 0.1 s takes a tenth off the pan's
// drift and its shake, a longer look lets the follower's shake in on a
// still camera (0.15 s: 0.29 px instead of 0.18).
constexpr double kGapLookSeconds = 0.1;

// A stream or a scene starts with both springs at rest on a guess (the mean
// of its first frames), which the follower corrects within a second: not an
// intended motion, and the shake level is not known yet either.  The
// follower is let in between these times after the start, in seconds
// (without, a still hand-held camera kept 0.448 px of jitter instead of
// 0.310, docs/algorithm.md).
constexpr double kFollowAllowedFrom = 2.0 / 3.0;
constexpr double kFollowAllowedFully = 2.0;

double smooth_step(double from, double to, double x) {
  const double u = std::clamp((x - from) / (to - from), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

// Keeps the ratio finite on a path with no shake at all.
constexpr double kTinyShake = 1e-9;

Similarity square(const Similarity& s) {
  return {s.dx * s.dx, s.dy * s.dy, s.angle * s.angle,
          s.log_scale * s.log_scale};
}

bool finite(const Similarity& s) {
  return std::isfinite(s.dx) && std::isfinite(s.dy) &&
         std::isfinite(s.angle) && std::isfinite(s.log_scale);
}

}  // namespace

void ShakeLevel::add(const Similarity& residual, double dt) {
  if (!(dt > 0.0) || !finite(residual)) return;
  // An exponential average over time, divided by the weight it has
  // gathered so far: early frames count fully instead of being averaged
  // with zeros.
  const double a = 1.0 - std::exp(-dt / kTimeConstant);
  const double keep = weight_ == 0.0 ? 0.0 : 1.0 - a;
  mean_square_ = mean_square_ * keep + square(residual) * a;
  weight_ = weight_ * keep + a;
}

Similarity ShakeLevel::rms() const {
  if (weight_ <= 0.0) return Similarity();
  const Similarity m = mean_square_ * (1.0 / weight_);
  return {std::sqrt(m.dx), std::sqrt(m.dy), std::sqrt(m.angle),
          std::sqrt(m.log_scale)};
}

double follow_weight(double smooth, double follow, double shake_rms) {
  const double ratio =
      std::fabs(follow - smooth) / std::max(shake_rms, kTinyShake);
  if (!std::isfinite(ratio)) return 0.0;  // a broken path is not a pan
  return smooth_step(kFollowStart, kFollowFull, ratio);
}

SpringSettings follower_settings(const SpringSettings& s) {
  SpringSettings f = s;
  if (!has_follower(s)) return f;
  f.k = std::max(s.k_follow, s.k);
  f.k_rotation = std::max(s.k_follow, s.k_rotation);
  return f;
}

bool has_follower(const SpringSettings& s) {
  return std::isfinite(s.k_follow) &&
         (s.k_follow > s.k || s.k_follow > s.k_rotation);
}

void VirtualCamera::start(const Similarity& position, const Similarity& path,
                          const Similarity& lead) {
  smooth_.start(position, path, lead);
  follow_.start(position, path, lead);
  shake_.reset();
  weights_ = Similarity();
  seconds_ = 0.0;
}

Similarity VirtualCamera::advance(const Similarity& path,
                                  const Similarity& lead,
                                  const Similarity& measured, double dt,
                                  const SpringSettings& settings,
                                  bool hold_weights) {
  const Similarity x = smooth_.advance(path, lead, dt, settings);
  if (!(dt > 0.0)) return x;  // the springs held: nothing else moves either
  seconds_ += dt;
  if (!has_follower(settings)) {
    // Off, the follower shadows the smoothing spring, so that turning it on
    // while playing starts from no gap instead of one left from before.
    follow_ = smooth_;
    shake_.add(measured - x, dt);
    weights_ = Similarity();
    return x;
  }
  const Similarity y =
      follow_.advance(path, lead, dt, follower_settings(settings));
  // The shake: the measured path's motion about the follower, whose lag on
  // a pan is small (about the smoothing spring, the level would grow with
  // the very lag it must reveal).  Unlike the Gaussian's residual it holds
  // the slower part of the shake too, whatever the frame rate, which is
  // what sets the two springs apart.
  shake_.add(measured - y, dt);
  if (!hold_weights) update_weights();
  // The smoothing spring itself is pulled onto the follower, velocity and
  // guide too, rather than only the output blended: left alone it would
  // still be catching up long after a pan stopped, the output on the
  // follower (and its shake) all that time.
  smooth_.pull_towards(follow_, weights_);
  return smooth_.position();
}

void VirtualCamera::update_weights() {
  const Similarity rms = shake_.rms();
  const Similarity x = smooth_.position() + smooth_.velocity() * kGapLookSeconds;
  const Similarity y = follow_.position() + follow_.velocity() * kGapLookSeconds;
  weights_ = Similarity{follow_weight(x.dx, y.dx, rms.dx),
                        follow_weight(x.dy, y.dy, rms.dy),
                        follow_weight(x.angle, y.angle, rms.angle),
                        follow_weight(x.log_scale, y.log_scale, rms.log_scale)} *
             smooth_step(kFollowAllowedFrom, kFollowAllowedFully, seconds_);
}

}  // namespace stableflow
