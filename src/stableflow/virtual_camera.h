// The final path: the smoothing spring, and a stiffer follower the output
// moves over to while the smoothing spring lags behind an intended motion.
#pragma once

#include "spring_damper.h"
#include "types.h"

namespace stableflow {

// How large the shake is on each axis: the running RMS of the measured path
// about the follower, over the last seconds.  An intended motion hardly
// shows in it: the follower keeps close to a pan.
class ShakeLevel {
 public:
  void reset() { *this = ShakeLevel(); }
  // `residual` = measured path - the follower at one frame, `dt` seconds
  // after the previous one.
  void add(const Similarity& residual, double dt);
  // The RMS per axis; zero before the first frame.
  Similarity rms() const;

  static constexpr double kTimeConstant = 2.0;  // seconds

 private:
  Similarity mean_square_;
  double weight_ = 0.0;  // sum of the averaging weights so far (< 1 early)
};

// Per axis, how far the output moves from the smoothing spring `smooth` to
// the follower `follow`: 0 while they are within 0.3 shake RMS of each other
// (both just smoothing the same shake differently), 1 beyond 0.9 (the
// smoothing spring has fallen behind an intended motion), a smooth step in
// between so that the output's velocity does not jump.
double follow_weight(double smooth, double follow, double shake_rms);

// The virtual camera of the first pass.  With a follower (`k_follow` above
// the smoothing spring's constant), after both springs advance a frame,
// each axis of the smoothing spring X (position, velocity, guide) is pulled
//   X += w (Y - X),  w = follow_weight(X, Y, shake RMS)
// towards the follower Y, the same spring at `k_follow`, and X is the
// output.  The gap is taken where X and Y will be a moment later at their
// present velocities: at the end of a pan X, carried at the pan's speed, is
// held on Y until its velocity agrees with Y's instead of being let go to
// run on past the stop.  On a still or merely shaken camera X and Y stay close, w = 0 and
// X smooths alone; when a pan starts or stops, X trails it by many times the
// shake where the stiff Y keeps up, and is carried along with Y instead of
// catching up slowly afterwards (a "rubber band").
class VirtualCamera {
 public:
  bool started() const { return smooth_.started(); }
  // Starts at rest at `position` with the path at `path` and the guide's
  // lead at `lead` (see SpringDamperPath::start).
  void start(const Similarity& position, const Similarity& path,
             const Similarity& lead);
  // One frame: `path` is what the springs are tied to (the Gaussian),
  // `measured` the measured path at that frame, `lead` the guide's lead.
  // `hold_weights` keeps the last frame's weights (where the Gaussian's
  // window is cut short: see Stabilizer::first_pass).
  Similarity advance(const Similarity& path, const Similarity& lead,
                     const Similarity& measured, double dt,
                     const SpringSettings& settings,
                     bool hold_weights = false);
  // The weights of the last frame (dx, dy, angle, log_scale fields).
  const Similarity& weights() const { return weights_; }

 private:
  void update_weights();

  SpringDamperPath smooth_, follow_;
  ShakeLevel shake_;
  Similarity weights_;
  double seconds_ = 0.0;  // since the start
};

// The follower's constants: `k_follow` on every axis, never softer than the
// smoothing spring there; whether there is a follower at all.
SpringSettings follower_settings(const SpringSettings& settings);
bool has_follower(const SpringSettings& settings);

}  // namespace stableflow
