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
  double x, v, g;  // position, velocity, guide (kIntent)

  State operator+(const State& o) const { return {x + o.x, v + o.v, g + o.g}; }
  State operator*(double f) const { return {x * f, v * f, g * f}; }
};

}  // namespace

int SpringDamperAxis::substeps(double dt, double k) {
  if (!(dt > 0.0) || !(k > 0.0)) return 1;
  const double n = std::ceil(std::sqrt(k) * dt / kMaxPhaseStep);
  return static_cast<int>(std::clamp(n, 1.0, double(kMaxSubsteps)));
}

double SpringDamperAxis::advance(double path_before, double path,
                                 double lead_before, double lead, double dt,
                                 double k, DamperAnchor anchor) {
  if (!(dt > 0.0) || !std::isfinite(path) || !std::isfinite(path_before) ||
      !std::isfinite(lead) || !std::isfinite(lead_before)) {
    return x_;
  }
  const double w = std::sqrt(k);
  const double c = 2.0 * w;
  const double path_velocity = (path - path_before) / dt;
  const double lead_velocity = (lead - lead_before) / dt;
  const int n = substeps(dt, k);
  const double h = dt / n;

  // p(t) is linear across the frame interval; tau is time since its start.
  auto derivative = [&](double tau, const State& s) {
    const double p = path_before + path_velocity * tau;
    const double q = lead_before + lead_velocity * tau;
    const double guide_velocity = w * (q - s.g);
    double reference = 0.0;  // kRest
    if (anchor == DamperAnchor::kPath) reference = path_velocity;
    if (anchor == DamperAnchor::kIntent) reference = guide_velocity;
    return State{s.v, k * (p - s.x) + c * (reference - s.v), guide_velocity};
  };

  State s{x_, v_, guide_};
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const State k1 = derivative(t, s);
    const State k2 = derivative(t + h / 2, s + k1 * (h / 2));
    const State k3 = derivative(t + h / 2, s + k2 * (h / 2));
    const State k4 = derivative(t + h, s + k3 * h);
    s = s + (k1 + k2 * 2 + k3 * 2 + k4) * (h / 6);
  }
  x_ = s.x;
  v_ = s.v;
  guide_ = s.g;
  return x_;
}

void SpringDamperAxis::pull_towards(const SpringDamperAxis& other,
                                    double weight) {
  // Nothing to do at 0 (and a broken other state must not leak in as
  // 0 * NaN).
  if (!(weight > 0.0)) return;
  x_ += weight * (other.x_ - x_);
  v_ += weight * (other.v_ - v_);
  guide_ += weight * (other.guide_ - guide_);
}

Similarity SpringDamperPath::position() const {
  return {x_.position(), y_.position(), angle_.position(), scale_.position()};
}

Similarity SpringDamperPath::velocity() const {
  return {x_.velocity(), y_.velocity(), angle_.velocity(), scale_.velocity()};
}

void SpringDamperPath::pull_towards(const SpringDamperPath& other,
                                    const Similarity& w) {
  x_.pull_towards(other.x_, w.dx);
  y_.pull_towards(other.y_, w.dy);
  angle_.pull_towards(other.angle_, w.angle);
  scale_.pull_towards(other.scale_, w.log_scale);
}

void SpringDamperPath::reset(const Similarity& start) {
  x_.reset(start.dx);
  y_.reset(start.dy);
  angle_.reset(start.angle);
  scale_.reset(start.log_scale);
  last_path_ = last_lead_ = start;
  started_ = true;
}

void SpringDamperPath::start(const Similarity& position,
                             const Similarity& path, const Similarity& lead) {
  reset(position);
  last_path_ = path;
  last_lead_ = lead;
}

Similarity SpringDamperPath::advance(const Similarity& path,
                                     const Similarity& lead, double dt,
                                     const SpringSettings& s) {
  if (!started_) {
    reset(path);
    last_lead_ = lead;
    return path;
  }
  const Similarity& p0 = last_path_;
  const Similarity& q0 = last_lead_;
  Similarity out;
  out.dx = x_.advance(p0.dx, path.dx, q0.dx, lead.dx, dt, s.k, s.anchor);
  out.dy = y_.advance(p0.dy, path.dy, q0.dy, lead.dy, dt, s.k, s.anchor);
  out.angle = angle_.advance(p0.angle, path.angle, q0.angle, lead.angle, dt,
                             s.k_rotation, s.anchor);
  out.log_scale = scale_.advance(p0.log_scale, path.log_scale, q0.log_scale,
                                 lead.log_scale, dt, s.k, s.anchor);
  last_path_ = path;
  last_lead_ = lead;
  return out;
}

}  // namespace stableflow
