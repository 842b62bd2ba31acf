#include "path_planner.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kBand = 3;  // entries a row keeps: the diagonal and two below

// The second-difference stencil over three consecutive frames.
constexpr double kStencil[3] = {1.0, -2.0, 1.0};

// Cholesky factor of a symmetric positive definite band matrix of half
// bandwidth 2, in place: band[i * 3 + k] = A(i, i - k) becomes L(i, i - k).
bool band_cholesky(std::vector<double>& band, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = std::min<size_t>(2, i); k >= 1; --k) {
      const size_t j = i - k;
      double s = band[i * kBand + k];
      // sum over m < j of L(i, m) L(j, m), within both rows' bands.
      for (size_t m = (i >= 2 ? i - 2 : 0); m < j; ++m)
        s -= band[i * kBand + (i - m)] * band[j * kBand + (j - m)];
      band[i * kBand + k] = s / band[j * kBand];
    }
    double d = band[i * kBand];
    for (size_t k = 1; k <= std::min<size_t>(2, i); ++k)
      d -= band[i * kBand + k] * band[i * kBand + k];
    if (!(d > 0.0)) return false;
    band[i * kBand] = std::sqrt(d);
  }
  return true;
}

// Solves L L^T x = b in place on `x` (holding b).
void band_solve(const std::vector<double>& chol, size_t n,
                std::vector<double>& x) {
  for (size_t i = 0; i < n; ++i) {
    double s = x[i];
    for (size_t k = 1; k <= std::min<size_t>(2, i); ++k)
      s -= chol[i * kBand + k] * x[i - k];
    x[i] = s / chol[i * kBand];
  }
  for (size_t i = n; i-- > 0;) {
    double s = x[i];
    for (size_t k = 1; k <= 2 && i + k < n; ++k)
      s -= chol[(i + k) * kBand + k] * x[i + k];
    x[i] = s / chol[i * kBand];
  }
}

}  // namespace

double planner_alpha(double cutoff_hz, double rate_hz) {
  // The gain 1 / (1 + alpha w^4), w = 2 sin(pi f / rate), is one half
  // where alpha w^4 = 1.
  const double f = std::min(cutoff_hz / std::max(rate_hz, 1e-6), 0.49);
  const double w = 2.0 * std::sin(kPi * std::max(f, 1e-6));
  return 1.0 / (w * w * w * w);
}

void AxisPlanner::reset() { warm_state_.clear(); }

void AxisPlanner::build(const Problem& p) {
  const size_t n = p.count;
  band_.assign(n * kBand, 0.0);
  rhs_.assign(p.measured, p.measured + n);
  for (size_t i = 0; i < n; ++i) band_[i * kBand] = 1.0;
  // Each second difference over extended frames e - 2, e - 1, e, where
  // e < past_count are the fixed past values.
  const long past = p.past_count;
  const long total = past + static_cast<long>(n);
  for (long e = 2; e < total; ++e) {
    double fixed = 0.0;  // the stencil's part on fixed values
    for (int t = 0; t < 3; ++t) {
      const long q = e - 2 + t;
      if (q < past) fixed += kStencil[t] * p.past[2 - past + q];
    }
    for (int t = 0; t < 3; ++t) {
      const long qi = e - 2 + t - past;
      if (qi < 0) continue;
      rhs_[qi] -= p.alpha * kStencil[t] * fixed;
      for (int u = 0; u <= t; ++u) {
        const long qj = e - 2 + u - past;
        if (qj < 0) continue;
        band_[qi * kBand + (qi - qj)] += p.alpha * kStencil[t] * kStencil[u];
      }
    }
  }
}

bool AxisPlanner::solve_free(const Problem& p,
                             const std::vector<signed char>& state,
                             std::vector<double>& x) {
  const size_t n = p.count;
  free_index_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (state[i] > 0) x[i] = p.measured[i] + p.hi[i];
    if (state[i] < 0) x[i] = p.measured[i] + p.lo[i];
    if (state[i] == 0) free_index_.push_back(i);
  }
  const size_t m = free_index_.size();
  chol_.assign(m * kBand, 0.0);
  work_.assign(m, 0.0);
  for (size_t a = 0; a < m; ++a) {
    const size_t i = free_index_[a];
    double r = rhs_[i];
    for (size_t j = (i >= 2 ? i - 2 : 0); j <= std::min(i + 2, n - 1); ++j)
      if (state[j] != 0) r -= band_entry(i, j) * x[j];
    work_[a] = r;
    for (size_t k = 0; k <= std::min<size_t>(2, a); ++k) {
      const size_t j = free_index_[a - k];
      if (i - j <= 2) chol_[a * kBand + k] = band_entry(i, j);
    }
  }
  if (!band_cholesky(chol_, m)) return false;
  band_solve(chol_, m, work_);
  for (size_t a = 0; a < m; ++a) x[free_index_[a]] = work_[a];
  return true;
}

bool AxisPlanner::active_set_steps(const Problem& p, int max_steps,
                                   int& steps) {
  const size_t n = p.count;
  for (int step = 0; step < max_steps; ++step) {
    ++steps;
    if (!solve_free(p, state_, x_)) return false;
    // Multipliers of the active bounds: b - A x there (positive pushes
    // against an upper bound, negative against a lower one).
    for (size_t i = 0; i < n; ++i) {
      multiplier_[i] = 0.0;
      if (state_[i] == 0) continue;
      double ax = 0.0;
      for (size_t j = (i >= 2 ? i - 2 : 0); j <= std::min(i + 2, n - 1); ++j)
        ax += band_entry(i, j) * x_[j];
      multiplier_[i] = rhs_[i] - ax;
    }
    previous_state_ = state_;
    for (size_t i = 0; i < n; ++i) {
      const double scale = band_[i * kBand];
      const double hi = p.measured[i] + p.hi[i], lo = p.measured[i] + p.lo[i];
      if (p.hi[i] - p.lo[i] <= 1e-12)
        state_[i] = 1;  // no room: held at the bound
      else if (multiplier_[i] + scale * (x_[i] - hi) > 0.0)
        state_[i] = 1;
      else if (multiplier_[i] + scale * (x_[i] - lo) < 0.0)
        state_[i] = -1;
      else
        state_[i] = 0;
    }
    // The same active set twice: every condition of optimality holds.
    if (state_ == previous_state_) return true;
  }
  return false;
}

int AxisPlanner::plan(const Problem& p, std::vector<double>& out) {
  const size_t n = p.count;
  out.assign(n, 0.0);
  if (n == 0) return 0;
  build(p);
  multiplier_.assign(n, 0.0);
  x_.assign(p.measured, p.measured + n);
  // The warm start: last frame's active set, one frame on.  The method
  // can cycle from a poor start; then it starts again from the plan
  // without bounds, from which it is seen to converge in a few steps.
  state_.assign(n, 0);
  const bool warm = warm_state_.size() > 1;
  for (size_t i = 0; i + 1 < warm_state_.size() && i < n; ++i)
    state_[i] = warm_state_[i + 1];
  int steps = 0;
  bool solved = active_set_steps(p, warm ? kMaxSteps / 3 : kMaxSteps, steps);
  if (!solved && warm) {
    state_.assign(n, 0);
    solved = active_set_steps(p, kMaxSteps, steps);
  }
  // Not converged (never seen in the tests; a guard): the last iterate,
  // brought inside the bounds, is still a valid path.
  for (size_t i = 0; i < n; ++i)
    out[i] = std::clamp(x_[i], p.measured[i] + p.lo[i], p.measured[i] + p.hi[i]);
  warm_state_ = solved ? state_ : std::vector<signed char>();
  return steps;
}

double AxisPlanner::band_entry(size_t i, size_t j) const {
  return i >= j ? band_[i * kBand + (i - j)] : band_[j * kBand + (j - i)];
}

double PathPlanner::crop_zoom(double crop) {
  return 1.0 / (1.0 - std::clamp(crop, 0.0, 0.5));
}

double PathPlanner::angle_margin(const PlannerSettings& s) const {
  // Rotation turns the crop window's corners by about angle * (half the
  // window's width) vertically: let it take at most half the vertical
  // margin, the tighter one on a landscape frame.
  const double hw = 0.5 * width_, hh = 0.5 * height_;
  const double kept = 1.0 - std::clamp(s.crop, 0.0, 0.5);
  const double by_crop =
      0.5 * std::min(hh, hw) * (1.0 - kept) / (std::max(hw, hh) * kept);
  return std::max(0.0, std::min(s.max_angle, by_crop));
}

void PathPlanner::reset() {
  x_.reset();
  y_.reset();
  angle_.reset();
}

void PathPlanner::plan_axis(AxisPlanner& planner, double Similarity::*axis,
                            const std::vector<Similarity>& measured,
                            const std::vector<Similarity>& past,
                            double alpha) {
  const size_t n = measured.size();
  measured_axis_.resize(n);
  for (size_t j = 0; j < n; ++j) measured_axis_[j] = measured[j].*axis;
  AxisPlanner::Problem p;
  p.measured = measured_axis_.data();
  p.lo = lo_.data();
  p.hi = hi_.data();
  p.count = n;
  p.alpha = alpha;
  p.past_count = static_cast<int>(std::min<size_t>(past.size(), 2));
  for (int k = 0; k < p.past_count; ++k)
    p.past[2 - p.past_count + k] = past[past.size() - p.past_count + k].*axis;
  planner.plan(p, axis_plan_);
  for (size_t j = 0; j < n; ++j) plan_[j].*axis = axis_plan_[j];
}

const std::vector<Similarity>& PathPlanner::plan(
    const std::vector<Similarity>& measured,
    const std::vector<Similarity>& past, double rate_hz,
    const PlannerSettings& settings) {
  const size_t n = measured.size();
  plan_ = measured;  // the scale axis (and any axis not planned) as measured
  if (n == 0) return plan_;
  const double alpha = planner_alpha(settings.cutoff_hz, rate_hz);
  const double crop = std::clamp(settings.crop, 0.0, 0.5);
  const double kept = 1.0 - crop;
  const double hw = 0.5 * width_, hh = 0.5 * height_;

  const double angle_room = angle_margin(settings);
  lo_.assign(n, -angle_room);
  hi_.assign(n, angle_room);
  plan_axis(angle_, &Similarity::angle, measured, past, alpha);

  // What each frame's rotation leaves of the margin: a turn by a moves the
  // window's corners by a * (the other half side) on each axis, and turns
  // the shift on the other axis into this one by a * that shift.  x is
  // planned before y is known, so it reserves y's largest shift; y then
  // takes x's planned one.  A little is kept back for the second-order
  // terms this linear bound leaves out.
  constexpr double kSafety = 0.99;
  const double room_x = hw * crop, room_y = hh * crop;
  auto turn = [&](size_t j) {
    return std::fabs(plan_[j].angle - measured[j].angle);
  };
  for (size_t j = 0; j < n; ++j) {
    hi_[j] = std::max(0.0, kSafety * (room_x - turn(j) * (hh * kept + room_y)));
    lo_[j] = -hi_[j];
  }
  plan_axis(x_, &Similarity::dx, measured, past, alpha);
  for (size_t j = 0; j < n; ++j) {
    const double shift_x = std::fabs(plan_[j].dx - measured[j].dx);
    hi_[j] = std::max(0.0, kSafety * (room_y - turn(j) * (hw * kept + shift_x)));
    lo_[j] = -hi_[j];
  }
  plan_axis(y_, &Similarity::dy, measured, past, alpha);
  return plan_;
}

}  // namespace stableflow
