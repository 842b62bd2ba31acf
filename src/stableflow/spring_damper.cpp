#include "spring_damper.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

// sqrt(k) * h at most this: RK4's local error on the oscillator grows like
// (sqrt(k) h)^5 / 120, about 3e-8 of the amplitude per substep here.
constexpr double kMaxPhaseStep = 0.1;
constexpr int kMaxSubsteps = 4000;

struct State {
  double x, v;
};

}  // namespace

int SpringDamperAxis::substeps(double dt, double k) {
  if (!(dt > 0.0) || !(k > 0.0)) return 1;
  const double n = std::ceil(std::sqrt(k) * dt / kMaxPhaseStep);
  return static_cast<int>(std::clamp(n, 1.0, double(kMaxSubsteps)));
}

double SpringDamperAxis::advance(double path_before, double path, double dt,
                                 double k, DamperAnchor anchor) {
  if (!(dt > 0.0) || !std::isfinite(path) || !std::isfinite(path_before)) {
    return x_;
  }
  const double c = 2.0 * std::sqrt(k);
  const double path_velocity = (path - path_before) / dt;
  const double damper_reference =
      anchor == DamperAnchor::kPath ? path_velocity : 0.0;
  const int n = substeps(dt, k);
  const double h = dt / n;

  // p(t) is linear across the frame interval; tau is time since its start.
  auto derivative = [&](double tau, const State& s) {
    const double p = path_before + path_velocity * tau;
    return State{s.v, k * (p - s.x) + c * (damper_reference - s.v)};
  };

  State s{x_, v_};
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const State k1 = derivative(t, s);
    const State k2 =
        derivative(t + h / 2, {s.x + h / 2 * k1.x, s.v + h / 2 * k1.v});
    const State k3 =
        derivative(t + h / 2, {s.x + h / 2 * k2.x, s.v + h / 2 * k2.v});
    const State k4 = derivative(t + h, {s.x + h * k3.x, s.v + h * k3.v});
    s.x += h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
    s.v += h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  }
  x_ = s.x;
  v_ = s.v;
  return x_;
}

void SpringDamperPath::reset(const Similarity& start) {
  x_.reset(start.dx);
  y_.reset(start.dy);
  angle_.reset(start.angle);
  scale_.reset(start.log_scale);
  last_path_ = start;
  started_ = true;
}

Similarity SpringDamperPath::advance(const Similarity& path, double dt,
                                     const SpringSettings& s) {
  if (!started_) {
    reset(path);
    return path;
  }
  Similarity out;
  out.dx = x_.advance(last_path_.dx, path.dx, dt, s.k, s.anchor);
  out.dy = y_.advance(last_path_.dy, path.dy, dt, s.k, s.anchor);
  out.angle =
      angle_.advance(last_path_.angle, path.angle, dt, s.k_rotation, s.anchor);
  out.log_scale =
      scale_.advance(last_path_.log_scale, path.log_scale, dt, s.k, s.anchor);
  last_path_ = path;
  return out;
}

}  // namespace stableflow
