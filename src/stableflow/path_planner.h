// The path planner: the smoothest camera path, over the frames ahead, whose
// crop window stays inside every frame.
#pragma once

#include <cstddef>
#include <vector>

#include "types.h"

namespace stableflow {

// One axis of the plan, a small quadratic programme solved exactly:
//
//   minimise  sum_j (F_j - P_j)^2 + alpha * sum_j (F_j - 2 F_{j-1} + F_{j-2})^2
//   subject to  lo_j <= F_j - P_j <= hi_j
//
// over F_0 .. F_{n-1}, with the planned path's two previous values (already
// shown, so fixed) taken into the second differences.  P is the measured
// path, F the planned one.  Without the bounds this is a Whittaker smoother:
// a zero-phase low-pass with gain 1 / (1 + alpha (2 sin(pi f / rate))^4),
// which passes a steady pan exactly (its second difference is zero) and
// removes sway above its cut-off; the bounds keep the correction F - P
// inside the crop margin, and the plan bends early to stay there instead
// of being clipped when it arrives.
//
// The solver is a primal-dual active set method (each step one banded
// Cholesky solve over the free frames), warm-started from the previous
// frame's active set shifted by one: one to five steps a frame.
class AxisPlanner {
 public:
  struct Problem {
    const double* measured = nullptr;  // P_0 .. P_{n-1}
    const double* lo = nullptr;        // bounds on F_j - P_j (lo_j <= 0 <= hi_j)
    const double* hi = nullptr;
    size_t count = 0;
    // F_{-2}, F_{-1}: the last values shown, when there are (0, 1 or 2).
    double past[2] = {0.0, 0.0};
    int past_count = 0;
    double alpha = 0.0;                // weight of the second differences
  };

  // Plans F_0 .. F_{n-1} into `out` (resized); returns the steps taken.
  int plan(const Problem& p, std::vector<double>& out);

  // Forgets the warm start (a new stream or scene).
  void reset();

  static constexpr int kMaxSteps = 60;

 private:
  void build(const Problem& p);
  // Active-set steps from state_ until it repeats (true) or max_steps.
  bool active_set_steps(const Problem& p, int max_steps, int& steps);
  double band_entry(size_t i, size_t j) const;  // A(i, j), |i - j| <= 2
  bool solve_free(const Problem& p, const std::vector<signed char>& state,
                  std::vector<double>& x);

  // The problem's matrix in band storage: band_[i * 3 + k] = A(i, i - k).
  std::vector<double> band_, rhs_;
  std::vector<double> chol_, work_;
  std::vector<size_t> free_index_;
  std::vector<double> x_, multiplier_;
  std::vector<signed char> state_, previous_state_;
  // The last plan's active set, shifted by one frame for the next.
  std::vector<signed char> warm_state_;
};

// The weight alpha of AxisPlanner for a cut-off of `cutoff_hz` at
// `rate_hz` frames a second: the frequency whose gain is one half.
double planner_alpha(double cutoff_hz, double rate_hz);

struct PlannerSettings {
  double crop = 0.15;       // share of the width and of the height given up
  double cutoff_hz = 0.25;  // motion slower than this is followed
  double max_angle = 0.0;   // radians; 0 = no rotation correction
};

// Plans the whole correction frame by frame.  Rotation is planned first,
// within its own bound; each frame's translation margin is then what the
// crop leaves once that frame's rotation has turned the crop window's
// corners, so the window stays inside the frame on every axis at once.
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
  // The largest rotation correction the planner uses at this size and crop.
  double angle_margin(const PlannerSettings& settings) const;

 private:
  void plan_axis(AxisPlanner& planner, double Similarity::*axis,
                 const std::vector<Similarity>& measured,
                 const std::vector<Similarity>& past, double alpha);

  int width_, height_;
  AxisPlanner x_, y_, angle_;
  std::vector<double> measured_axis_, lo_, hi_, axis_plan_;
  std::vector<Similarity> plan_;
};

}  // namespace stableflow
