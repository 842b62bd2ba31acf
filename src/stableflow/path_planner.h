// The path planner: the smoothest camera path, over the frames ahead, whose
// crop window stays inside every frame.
#pragma once

#include <cstddef>
#include <vector>

#include "quadratic_program.h"
#include "types.h"

namespace stableflow {

// The weight alpha of the planners' second differences for a cut-off of
// `cutoff_hz` at `rate_hz` frames a second: the frequency whose gain is one
// half.
double planner_alpha(double cutoff_hz, double rate_hz);

// One axis's part of a plan's objective,
//
//   weight * [ sum_j (F_j - P_j)^2 + alpha * sum_j (F_j - 2 F_{j-1} + F_{j-2})^2 ]
//
// over F_0 .. F_{n-1}, with up to two fixed values before F_0 (the frames
// already shown) taken into the second differences: its Hessian entries
// (at variables offset .. offset + n - 1) and its linear term.  Without
// bounds this is a Whittaker smoother: a zero-phase low-pass with gain
// 1 / (1 + alpha (2 sin(pi f / rate))^4), which passes a steady pan
// exactly (its second difference is zero) and removes sway above its
// cut-off.
struct AxisObjective {
  const double* measured = nullptr;  // P_0 .. P_{n-1}
  size_t count = 0;
  double past[2] = {0.0, 0.0};  // F_{-2}, F_{-1}: the last values shown
  int past_count = 0;           // how many of them there are (0, 1 or 2)
  double alpha = 0.0;
  double weight = 1.0;
};
// `hessian` may be null when only the linear term is wanted.
void add_axis_objective(const AxisObjective& axis, int offset,
                        std::vector<Eigen::Triplet<double>>* hessian,
                        Eigen::VectorXd& linear);

// Several axes' objectives side by side (each at the next variables), the
// Hessian factored again only when an axis's size, past, alpha or weight
// changes.
class StackedObjective {
 public:
  // Sets `linear` and, when needed, `qp`'s Hessian; false if that is not
  // positive definite.
  bool build(const std::vector<AxisObjective>& axes, QuadraticProgram& qp,
             Eigen::VectorXd& linear);
  // The Hessian's entries of the last build (repeated entries add up).
  const std::vector<Eigen::Triplet<double>>& hessian() const { return triplets_; }

 private:
  std::vector<double> key_, key_scratch_;
  std::vector<Eigen::Triplet<double>> triplets_;
};

// One axis planned alone, inside bounds on its correction:
//
//   minimise the AxisObjective  subject to  lo_j <= F_j - P_j <= hi_j
//
// The bounds keep the correction inside a margin, and the plan bends early
// to stay there instead of being clipped when it arrives.  Warm-started
// from the previous call's active bounds, shifted by one frame.
class AxisPlanner {
 public:
  struct Problem {
    const double* measured = nullptr;  // P_0 .. P_{n-1}
    const double* lo = nullptr;        // bounds on F_j - P_j (lo_j <= hi_j)
    const double* hi = nullptr;
    size_t count = 0;
    double past[2] = {0.0, 0.0};
    int past_count = 0;
    double alpha = 0.0;
  };

  // Plans F_0 .. F_{n-1} into `out` (resized); returns the solver's steps.
  int plan(const Problem& p, std::vector<double>& out);
  // Forgets the warm start (a new stream or scene).
  void reset() { warm_.clear(); }

 private:
  QuadraticProgram qp_;
  StackedObjective objective_;
  std::vector<AxisObjective> axes_;
  std::vector<SparseRow> rows_;
  std::vector<int> warm_, warm_next_;
  Eigen::VectorXd linear_, x_;
};

struct PlannerSettings {
  double crop = 0.15;       // the most of the width and height given up
  double cutoff_hz = 0.25;  // motion slower than this is followed
  double max_angle = 0.0;   // radians: the user's cap on the turn; 0 = no turn
  // Plans the crop window's size too, frame by frame between 1 - crop and
  // the whole frame, once the path is planned with the window at 1 - crop:
  // the largest window each frame's correction allows is a bound, and the
  // window's size is the smoothest path under those bounds (an AxisPlanner
  // drawn towards the whole frame, low-passed at zoom_cutoff_hz).  A
  // stretch of large shake is zoomed into ahead of time, a calm one keeps
  // more of the frame, and the zoom never follows the shake.  Off, the
  // window is 1 - crop throughout.
  bool plan_zoom = false;
  // 0.05 Hz: the zoom's breathing (its RMS about its own 1 s mean) on the
  // real clips at most 0.16%, at 0.1 Hz up to 0.24% (docs/algorithm.md).
  double zoom_cutoff_hz = 0.05;
  // The farthest the crop window's corners may fall outside the frame, as a
  // share of the width, for a border that fills what they uncover from
  // earlier frames.  Each frame's overflow is an unknown of the plan, its
  // square priced as the path's departure is: a frame's corners go out as
  // far as holding them in costs the path (the corner rows' multipliers),
  // which is at the peaks of a roll or a sway; where no corner binds,
  // not at all.  0: every corner inside.
  double fill_allowance = 0.0;
};

// Plans the correction's turn and shifts as one quadratic programme over
// the frames ahead: each axis's AxisObjective (the turn weighted by the mean
// square distance of the frame's pixels from its centre, so that a turn
// costs what it moves the picture), subject to every corner of the crop
// window, mapped back through that frame's correction, lying inside the
// frame.  A correction is a similarity, so a corner's source is
// R(-turn) (corner - shift): linear in the shifts, and taken to first order
// in the turn about the last plan's correction of the same frame, which it
// is close to; another pass relinearises where an exact corner still falls
// outside.  Each frame's margin thus goes to the turn or to the shift as
// that frame's shake needs, in the spirit of Grundmann, Kwatra and Essa's
// crop-window constraints (CVPR 2011).  With plan_zoom, the window's size
// is planned after (see PlannerSettings).
class PathPlanner {
 public:
  PathPlanner(int width, int height) : width_(width), height_(height) {}

  // `measured[0]` is the frame being output, the others the frames ahead
  // (as many as the look-ahead holds).  `past`: the planned path of the
  // last two frames shown, oldest first (fewer at the start of a scene).
  // Returns the plan for every frame given; plan[0] is this frame's path.
  const std::vector<Similarity>& plan(const std::vector<Similarity>& measured,
                                      const std::vector<Similarity>& past,
                                      double rate_hz,
                                      const PlannerSettings& settings);
  // The crop window's size of each frame of the last plan (the share of
  // the width and height it keeps): the output's zoom is its inverse.
  const std::vector<double>& kept() const { return kept_; }
  void reset();

  // The zoom that keeps the crop window of `crop` inside the frame.
  static double crop_zoom(double crop);
  // How far (px, > 0 outside) the farthest corner of a crop window keeping
  // `kept` of the frame falls outside it under `correction`, exactly.
  double corner_overflow(const Similarity& correction, double kept) const;
  // The solver's steps, the rows active at the solution and the
  // linearisation passes of the last plan.
  int steps() const { return steps_; }
  size_t active_rows() const { return qp_.active().size(); }
  int passes() const { return passes_; }
  // Whether the last plan's programme was solved (else its last iterate,
  // scaled inside, was used).
  bool solved() const { return solved_; }
  // The last pass's programme, for benchmarks against other solvers:
  // minimise 1/2 x^T H x - linear^T x subject to rows, x = (x, y, turn,
  // and with a fill allowance each frame's overflow).
  const std::vector<Eigen::Triplet<double>>& last_hessian() const {
    return objective_.hessian();
  }
  const Eigen::VectorXd& last_linear() const { return linear_; }
  const std::vector<SparseRow>& last_rows() const { return rows_; }
  const Eigen::VectorXd& last_solution() const { return x_; }

  // Per frame: 8 corner rows and 2 of the turn's cap; with a fill
  // allowance, 1 more bounding the frame's overflow.
  static constexpr int kRowsPerFrame = 10;
  static constexpr int kFillRowsPerFrame = 11;
  static constexpr int kMaxPasses = 3;

 private:
  double picture_weight() const;
  void build_rows(const std::vector<Similarity>& measured,
                  const PlannerSettings& settings);
  void read_solution(const std::vector<Similarity>& measured);
  void plan_window_size(const std::vector<Similarity>& measured,
                        double rate_hz, const PlannerSettings& settings);
  // Brings a frame whose corner is still more than `allowance` px outside
  // within it: its correction scaled towards none (which is always inside)
  // as far as it must be.
  void scale_inside(const std::vector<Similarity>& measured, double allowance);

  // The allowance in px, and the rows per frame, of the plan being made.
  double allowance_px(const PlannerSettings& settings) const;
  int rows_per_frame_ = kRowsPerFrame;

  int width_, height_;
  QuadraticProgram qp_;
  StackedObjective objective_;
  std::vector<AxisObjective> axes_;
  std::vector<SparseRow> rows_;
  std::vector<int> warm_, warm_next_;
  // Each frame's correction about which its corners are linearised: the
  // last plan's, one frame on.
  std::vector<Similarity> reference_, shifted_;
  AxisPlanner window_size_;
  std::vector<double> kept_shown_;  // the window's size of the last frames shown
  std::vector<double> ones_, size_lo_, size_hi_;
  Eigen::VectorXd linear_, x_;
  std::vector<double> axis_values_[3];
  std::vector<double> no_overflow_;
  std::vector<double> overflow_;  // each frame's planned overflow, px
  std::vector<Similarity> plan_;
  std::vector<double> kept_;
  int steps_ = 0, passes_ = 0;
  bool solved_ = false;
};

}  // namespace stableflow
