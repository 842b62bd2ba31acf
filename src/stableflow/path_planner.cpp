#include "path_planner.h"

#include "border.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The second-difference stencil over three consecutive frames.
constexpr double kStencil[3] = {1.0, -2.0, 1.0};

// The share of the crop margin kept back from the linearised corner rows,
// for what the first-order turn leaves out.
constexpr double kCornerSafety = 0.01;
// A corner this far outside (px) after a pass asks for another.
constexpr double kOverflowTolerance = 0.05;
// The price of a frame's overflow o (px), o^2 / 2 times this: a pixel of
// overflow squared costs what a pixel of the path's departure from the
// measured one does.  Much flatter (0.01) leaves the dual steps'
// dependence tests, which are relative, unable to tell the turn's small
// Schur entries from nothing: the solves at a roll's peaks fail (seen in
// test_planner).
constexpr double kFillCurvature = 1.0;

enum Axis { kX = 0, kY = 1, kTurn = 2, kAxes = 3 };

double Similarity::*axis_member(int axis) {
  switch (axis) {
    case kX: return &Similarity::dx;
    case kY: return &Similarity::dy;
    default: return &Similarity::angle;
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

void add_axis_objective(const AxisObjective& a, int offset,
                        std::vector<Eigen::Triplet<double>>* hessian,
                        Eigen::VectorXd& linear) {
  const long n = static_cast<long>(a.count);
  for (long i = 0; i < n; ++i) {
    if (hessian) hessian->emplace_back(offset + i, offset + i, a.weight);
    linear[offset + i] += a.weight * a.measured[i];
  }
  // Each second difference over extended frames e - 2, e - 1, e, where
  // e < past_count are the fixed past values.
  // Without second differences (an axis priced on its size alone, like a
  // frame's overflow) there is nothing more: no zero entries to widen the
  // Hessian's pattern.
  const long past = a.past_count;
  const double w = a.weight * a.alpha;
  if (w == 0.0) return;
  for (long e = 2; e < past + n; ++e) {
    double fixed = 0.0;  // the stencil's part on fixed values
    for (int t = 0; t < 3; ++t) {
      const long q = e - 2 + t;
      if (q < past) fixed += kStencil[t] * a.past[2 - past + q];
    }
    for (int t = 0; t < 3; ++t) {
      const long qi = e - 2 + t - past;
      if (qi < 0) continue;
      linear[offset + qi] -= w * kStencil[t] * fixed;
      for (int u = 0; hessian && u < 3; ++u) {
        const long qj = e - 2 + u - past;
        if (qj < 0) continue;
        hessian->emplace_back(offset + qi, offset + qj,
                              w * kStencil[t] * kStencil[u]);
      }
    }
  }
}

namespace {

// The last solve's active rows, one frame on (frame j becomes j - 1).
void shift_warm_start(const std::vector<int>& active, int rows_per_frame,
                      size_t rows, std::vector<int>& warm) {
  warm.clear();
  for (int r : active) {
    const int shifted = r - rows_per_frame;
    if (shifted >= 0 && static_cast<size_t>(shifted) < rows)
      warm.push_back(shifted);
  }
}

}  // namespace

bool StackedObjective::build(const std::vector<AxisObjective>& axes,
                             QuadraticProgram& qp, Eigen::VectorXd& linear) {
  // The Hessian depends on each axis's size, past, alpha and weight only:
  // a stream's frames share one factorization.
  key_scratch_.clear();
  size_t total = 0;
  for (const AxisObjective& a : axes) {
    key_scratch_.insert(key_scratch_.end(),
                        {double(a.count), double(a.past_count), a.alpha, a.weight});
    total += a.count;
  }
  linear.setZero(static_cast<Eigen::Index>(total));
  // The Hessian's entries only when it is to be factored again.
  const bool factored = qp.has_hessian() && key_scratch_ == key_;
  if (!factored) triplets_.clear();
  int offset = 0;
  for (const AxisObjective& a : axes) {
    add_axis_objective(a, offset, factored ? nullptr : &triplets_, linear);
    offset += static_cast<int>(a.count);
  }
  if (factored) return true;
  Eigen::SparseMatrix<double> h(total, total);
  h.setFromTriplets(triplets_.begin(), triplets_.end());
  key_ = key_scratch_;
  if (qp.set_hessian(h)) return true;
  key_.clear();
  return false;
}

int AxisPlanner::plan(const Problem& p, std::vector<double>& out) {
  const size_t n = p.count;
  out.assign(n, 0.0);
  if (n == 0) return 0;
  AxisObjective o;
  o.measured = p.measured;
  o.count = n;
  o.past[0] = p.past[0];
  o.past[1] = p.past[1];
  o.past_count = p.past_count;
  o.alpha = p.alpha;
  axes_.assign(1, o);
  if (!objective_.build(axes_, qp_, linear_)) {
    out.assign(p.measured, p.measured + n);
    return 0;
  }
  rows_.assign(2 * n, SparseRow());
  for (size_t j = 0; j < n; ++j) {
    SparseRow& upper = rows_[2 * j];
    upper.add(static_cast<int>(j), 1.0);
    upper.bound = p.measured[j] + p.hi[j];
    SparseRow& lower = rows_[2 * j + 1];
    lower.add(static_cast<int>(j), -1.0);
    lower.bound = -(p.measured[j] + p.lo[j]);
  }
  shift_warm_start(warm_, 2, rows_.size(), warm_next_);
  const QuadraticProgram::Status status =
      qp_.solve(linear_, rows_, x_, warm_next_);
  // Not solved (never seen in the tests; a guard): the last iterate,
  // brought inside the bounds, is still a valid path.
  for (size_t j = 0; j < n; ++j)
    out[j] = std::clamp(x_[j], p.measured[j] + p.lo[j], p.measured[j] + p.hi[j]);
  // An active bound holds exactly, not to the solver's rounding.
  if (status == QuadraticProgram::Status::kSolved)
    for (int r : qp_.active())
      out[r / 2] = r % 2 == 0 ? p.measured[r / 2] + p.hi[r / 2]
                              : p.measured[r / 2] + p.lo[r / 2];
  if (status == QuadraticProgram::Status::kSolved)
    warm_ = qp_.active();
  else
    warm_.clear();
  return qp_.steps();
}

double PathPlanner::crop_zoom(double crop) {
  return 1.0 / (1.0 - std::clamp(crop, 0.0, 0.5));
}

void PathPlanner::reset() {
  warm_.clear();
  reference_.clear();
  window_size_.reset();
  kept_shown_.clear();
}

double PathPlanner::corner_overflow(const Similarity& c, double kept) const {
  const double hw = 0.5 * width_, hh = 0.5 * height_;
  const double cs = std::cos(c.angle), sn = std::sin(c.angle);
  double worst = -1e300;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      // The corner's source: R(-turn) (corner - shift).
      const double ux = sx * hw * kept - c.dx, uy = sy * hh * kept - c.dy;
      const double px = cs * ux + sn * uy, py = -sn * ux + cs * uy;
      worst = std::max({worst, std::fabs(px) - hw, std::fabs(py) - hh});
    }
  }
  return worst;
}

double PathPlanner::picture_weight() const {
  // A pixel r from the centre moves r times a turn, and r^2 over a w x h
  // frame averages (w^2 + h^2) / 12.
  return (double(width_) * width_ + double(height_) * height_) / 12.0;
}

void PathPlanner::build_rows(const std::vector<Similarity>& measured,
                             const PlannerSettings& s) {
  const size_t n = measured.size();
  const int in = static_cast<int>(n);
  const double hw = 0.5 * width_, hh = 0.5 * height_;
  const double crop = std::clamp(s.crop, 0.0, 0.5), kept = 1.0 - crop;
  const double bound_x = hw - kCornerSafety * hw * crop;
  const double bound_y = hh - kCornerSafety * hh * crop;
  const double allowance = allowance_px(s);
  const bool fills = allowance > 0.0;
  rows_.assign(n * rows_per_frame_, SparseRow());
  for (size_t j = 0; j < n; ++j) {
    const Similarity& m = measured[j];
    const Similarity& c0 = reference_[j];
    const double cs = std::cos(c0.angle), sn = std::sin(c0.angle);
    const int fx = static_cast<int>(j), fy = in + fx, ft = 2 * in + fx;
    const int fo = 3 * in + fx;  // the frame's overflow, with an allowance
    SparseRow* row = &rows_[j * rows_per_frame_];
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        // The corner's source p = R(-turn) (w - shift) at the reference,
        // and its first-order change with the turn and the shifts:
        //   dp_x = p_y dturn - cos dshift_x - sin dshift_y
        //   dp_y = -p_x dturn + sin dshift_x - cos dshift_y
        // with each correction = F - P.  Each corner bounds the side it
        // lies on (the other side is a frame's width away).
        const double ux = sx * hw * kept - c0.dx, uy = sy * hh * kept - c0.dy;
        const double px = cs * ux + sn * uy, py = -sn * ux + cs * uy;
        const double turn0 = c0.angle + m.angle;
        SparseRow& rx = *row++;
        rx.add(ft, sx * py);
        rx.add(fx, -sx * cs);
        rx.add(fy, -sx * sn);
        if (fills) rx.add(fo, -1.0);
        rx.bound = bound_x - sx * (px - py * turn0 + cs * (c0.dx + m.dx) +
                                   sn * (c0.dy + m.dy));
        rx.normalize();
        SparseRow& ry = *row++;
        ry.add(ft, -sy * px);
        ry.add(fx, sy * sn);
        ry.add(fy, -sy * cs);
        if (fills) ry.add(fo, -1.0);
        ry.bound = bound_y - sy * (py + px * turn0 - sn * (c0.dx + m.dx) +
                                   cs * (c0.dy + m.dy));
        ry.normalize();
      }
    }
    // The user's cap on the turn.
    const double cap = std::max(0.0, s.max_angle);
    SparseRow& up = *row++;
    up.add(ft, 1.0);
    up.bound = m.angle + cap;
    SparseRow& down = *row++;
    down.add(ft, -1.0);
    down.bound = cap - m.angle;
    if (!fills) continue;
    // overflow <= the allowance.  No row keeps it from going negative:
    // that would only tighten the frame's corner rows, and its price is
    // least at 0, so at the solution it is a sum of the active corner
    // rows' multipliers over kFillCurvature, >= 0, and 0 where none is.
    SparseRow& most = *row++;
    most.add(fo, 1.0);
    most.bound = allowance;
  }
}

double PathPlanner::allowance_px(const PlannerSettings& s) const {
  return std::clamp(s.fill_allowance, 0.0, 0.5) * width_;
}

void PathPlanner::read_solution(const std::vector<Similarity>& measured) {
  const size_t n = measured.size();
  for (size_t j = 0; j < n; ++j) {
    plan_[j].dx = x_[j];
    plan_[j].dy = x_[n + j];
    plan_[j].angle = x_[2 * n + j];
  }
  overflow_.assign(n, 0.0);
  if (rows_per_frame_ == kFillRowsPerFrame)
    for (size_t j = 0; j < n; ++j) overflow_[j] = std::max(0.0, x_[3 * n + j]);
}

void PathPlanner::scale_inside(const std::vector<Similarity>& measured,
                               double allowance) {
  for (size_t j = 0; j < measured.size(); ++j) {
    const Similarity c = plan_[j] - measured[j];
    if (corner_overflow(c, kept_[j]) <= allowance) continue;
    double lo = 0.0, hi = 1.0;  // none is inside; all of it is not
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      (corner_overflow(c * mid, kept_[j]) <= allowance ? lo : hi) = mid;
    }
    plan_[j] = measured[j] + c * lo;
    plan_[j].log_scale = measured[j].log_scale;
  }
}

void PathPlanner::plan_window_size(const std::vector<Similarity>& measured,
                                   double rate_hz, const PlannerSettings& s) {
  // The largest window each frame's correction leaves inside the frame is
  // the inverse of the zoom it needs; the plan's window (1 - crop) always
  // fits.  The size is then planned towards the whole frame under those
  // bounds, as smooth as its own cut-off asks.
  const size_t n = measured.size();
  const double smallest = kept_[0];
  ones_.assign(n, 1.0);
  size_lo_.assign(n, smallest - 1.0);
  size_hi_.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const double need =
        needed_zoom(plan_[j] - measured[j], width_, height_, 1.0 / smallest);
    size_hi_[j] = std::max(1.0 / need, smallest) - 1.0;
  }
  AxisPlanner::Problem p;
  p.measured = ones_.data();
  p.lo = size_lo_.data();
  p.hi = size_hi_.data();
  p.count = n;
  p.past_count = static_cast<int>(std::min<size_t>(kept_shown_.size(), 2));
  for (int k = 0; k < p.past_count; ++k)
    p.past[2 - p.past_count + k] = kept_shown_[kept_shown_.size() - p.past_count + k];
  p.alpha = planner_alpha(s.zoom_cutoff_hz, rate_hz);
  window_size_.plan(p, kept_);
}

const std::vector<Similarity>& PathPlanner::plan(
    const std::vector<Similarity>& measured,
    const std::vector<Similarity>& past, double rate_hz,
    const PlannerSettings& settings) {
  const size_t n = measured.size();
  plan_ = measured;  // the scale axis (and any axis not planned) as measured
  kept_.assign(n, 1.0 - std::clamp(settings.crop, 0.0, 0.5));
  steps_ = passes_ = 0;
  solved_ = false;
  if (n == 0) return plan_;

  // The objective: x, y and the turn towards the measured path, and with a
  // fill allowance each frame's overflow at its price.
  const double allowance = allowance_px(settings);
  const int rows_per_frame = allowance > 0.0 ? kFillRowsPerFrame : kRowsPerFrame;
  if (rows_per_frame != rows_per_frame_) {
    warm_.clear();  // its rows are numbered for the other layout
    rows_per_frame_ = rows_per_frame;
  }
  const int past_count = static_cast<int>(std::min<size_t>(past.size(), 2));
  axes_.assign(allowance > 0.0 ? 4 : 3, AxisObjective());
  for (int a = 0; a < 3; ++a) {
    double Similarity::*member = axis_member(a);
    axis_values_[a].resize(n);
    for (size_t j = 0; j < n; ++j) axis_values_[a][j] = measured[j].*member;
    AxisObjective& o = axes_[a];
    o.measured = axis_values_[a].data();
    o.count = n;
    o.past_count = past_count;
    for (int k = 0; k < past_count; ++k)
      o.past[2 - past_count + k] = past[past.size() - past_count + k].*member;
    o.alpha = planner_alpha(settings.cutoff_hz, rate_hz);
    o.weight = a == kTurn ? picture_weight() : 1.0;
  }
  if (allowance > 0.0) {
    // kFillCurvature o^2 / 2, drawn towards no overflow.
    AxisObjective& o = axes_[3];
    no_overflow_.assign(n, 0.0);
    o.measured = no_overflow_.data();
    o.count = n;
    o.weight = kFillCurvature;
  }
  if (!objective_.build(axes_, qp_, linear_)) return plan_;

  // The reference each frame is linearised about: the last plan's
  // correction of the same frame (one on), the newest frames the last one's.
  if (reference_.empty()) reference_.assign(1, Similarity());
  shifted_.resize(n);
  for (size_t j = 0; j < n; ++j)
    shifted_[j] = reference_[std::min(j + 1, reference_.size() - 1)];
  reference_.swap(shifted_);

  shift_warm_start(warm_, rows_per_frame_, n * rows_per_frame_, warm_next_);
  bool solved = false;
  for (passes_ = 1; passes_ <= kMaxPasses; ++passes_) {
    build_rows(measured, settings);
    const QuadraticProgram::Status status =
        qp_.solve(linear_, rows_, x_, warm_next_);
    steps_ += qp_.steps();
    solved = status == QuadraticProgram::Status::kSolved;
    read_solution(measured);
    if (!solved) break;
    double worst = 0.0;
    for (size_t j = 0; j < n; ++j) {
      reference_[j] = plan_[j] - measured[j];
      reference_[j].log_scale = 0.0;
      const double planned = overflow_[j];
      worst = std::max(worst, corner_overflow(reference_[j], kept_[j]) - planned);
    }
    warm_next_ = qp_.active();
    if (worst <= kOverflowTolerance) break;
  }
  passes_ = std::min(passes_, kMaxPasses);
  solved_ = solved;
  if (solved) {
    warm_ = qp_.active();
  } else {
    // Not solved (a guard: never seen in the tests): the last iterate,
    // each frame scaled back inside, is still a valid path, and the next
    // frame starts afresh.
    warm_.clear();
    reference_.clear();
  }
  // The last pass may leave a corner a hair outside: bring it in exactly.
  scale_inside(measured, allowance);
  if (settings.plan_zoom) plan_window_size(measured, rate_hz, settings);
  kept_shown_.push_back(kept_[0]);
  if (kept_shown_.size() > 2) kept_shown_.erase(kept_shown_.begin());
  return plan_;
}

}  // namespace stableflow
