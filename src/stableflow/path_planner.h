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
void add_axis_objective(const AxisObjective& axis, int offset,
                        std::vector<Eigen::Triplet<double>>& hessian,
                        Eigen::VectorXd& linear);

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
    const double* lo = nullptr;        // bounds on F_j - P_j (lo_j <= 0 <= hi_j)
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
  size_t factored_count_ = 0;
  int factored_past_ = -1;
  double factored_alpha_ = -1.0;
  std::vector<Eigen::Triplet<double>> triplets_;
  std::vector<SparseRow> rows_;
  std::vector<int> warm_;
  Eigen::VectorXd linear_, x_;
};

struct PlannerSettings {
  double crop = 0.15;       // share of the width and of the height given up
  double cutoff_hz = 0.25;  // motion slower than this is followed
  double max_angle = 0.0;   // radians: the user's cap on the turn; 0 = none
};

// Plans the correction's turn and shifts as one quadratic programme over
// the frames ahead: each axis's AxisObjective (the turn weighted by the
// mean square distance of the frame's pixels from its centre, so that a
// turn costs what it moves the picture), subject to every corner of the
// crop window, mapped back through that frame's correction, lying inside
// the frame.  A correction is a similarity, so a corner's source is
// R(-turn) (corner - shift): linear in the shifts, and taken to first
// order in the turn about the last plan's correction of the same frame,
// which it is close to; a second pass relinearises where the exact corner
// still falls outside.  Each frame's margin thus goes to the turn or to
// the shift as that frame's shake needs, in the spirit of Grundmann,
// Kwatra and Essa's crop-window constraints (CVPR 2011).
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
  void reset();

  // The zoom that keeps the crop window of `crop` inside the frame.
  static double crop_zoom(double crop);
  // How far (px, > 0 outside) the crop window's farthest corner falls
  // outside the frame under `correction`, exactly.
  double corner_overflow(const Similarity& correction, double crop) const;
  // The solver's steps and the linearisation passes of the last plan.
  int steps() const { return steps_; }
  int passes() const { return passes_; }

  static constexpr int kRowsPerFrame = 10;  // 8 corner rows, 2 of the cap
  static constexpr int kMaxPasses = 3;

 private:
  double turn_weight() const;
  bool factor(size_t n, int past_count, double alpha);
  void build_rows(const std::vector<Similarity>& measured,
                  const PlannerSettings& settings);
  // Brings a plan whose solve failed inside the frame: each frame's
  // correction scaled towards none (which is always inside) as far as it
  // must be.
  void scale_inside(const std::vector<Similarity>& measured, double crop);

  int width_, height_;
  QuadraticProgram qp_;
  size_t factored_count_ = 0;
  int factored_past_ = -1;
  double factored_alpha_ = -1.0;
  std::vector<Eigen::Triplet<double>> triplets_;
  std::vector<SparseRow> rows_;
  std::vector<int> warm_;
  // Each frame's correction about which its corners are linearised: the
  // last plan's, one frame on.
  std::vector<Similarity> reference_;
  Eigen::VectorXd linear_, x_;
  std::vector<double> axis_;
  std::vector<Similarity> plan_;
  int steps_ = 0, passes_ = 0;
};

}  // namespace stableflow
