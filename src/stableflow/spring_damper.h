// The spring pass: the virtual camera as a unit mass on a critically damped
// spring, pulled along by the measured camera path.
#pragma once

#include "types.h"

namespace stableflow {

// What the damper pushes against.  See docs/algorithm.md for the equations.
enum class DamperAnchor {
  kPath,  // relative velocity to the path: follows pans with no lag
  kRest,  // absolute velocity: smoother, but trails any steady motion
  kIntent,  // velocity of a guide that follows the path at the spring's own
            // rate: rejects shake like kRest, and still follows pans
};

// One axis.  State: position x and velocity v of the virtual camera; input:
// the measured path p(t), linear between two frames.  With m = 1 and
// c = 2 sqrt(k) (damping ratio 1):
//   anchor kPath: x'' = k (p - x) + c (p' - x')
//   anchor kRest: x'' = k (p - x) - c x'
//   anchor kIntent: x'' = k (p - x) + c (g' - x'), g' = sqrt(k) (q - g)
// where q, what the guide follows, is the path itself or, when the caller
// can see ahead, the path a few frames later (a "lead").
// Time is in seconds, so k is in 1/s^2 and the undamped natural frequency is
// sqrt(k) rad/s whatever the frame rate.
class SpringDamperAxis {
 public:
  void reset(double position) {
    x_ = position;
    v_ = 0.0;
    guide_ = position;
  }
  // Advances by dt seconds while the path moves linearly from its previous
  // value to `path`.  Returns the new position.
  double advance(double path_before, double path, double dt, double k,
                 DamperAnchor anchor) {
    return advance(path_before, path, path_before, path, dt, k, anchor);
  }
  // The same with the guide following `lead` (linear from `lead_before`).
  double advance(double path_before, double path, double lead_before,
                 double lead, double dt, double k, DamperAnchor anchor);
  double position() const { return x_; }
  double velocity() const { return v_; }
  // Moves the whole state (position, velocity, guide) the share `weight`
  // of the way to `other`'s.
  void pull_towards(const SpringDamperAxis& other, double weight);

  // Substeps used for a step of dt at spring constant k: enough that
  // sqrt(k) * h stays small, where RK4's error is far below 1e-4 of the
  // motion (see docs/algorithm.md).
  static int substeps(double dt, double k);

 private:
  double x_ = 0.0;
  double v_ = 0.0;
  double guide_ = 0.0;  // g, the kIntent anchor's first-order follower
};

struct SpringSettings {
  // Softer than the thesis' 1.9: the follower takes the pans, so the
  // smoothing spring only has shake to smooth (docs/algorithm.md).
  double k = 0.7;           // translation and scale, 1/s^2
  double k_rotation = 0.7;  // rotation, 1/s^2
  DamperAnchor anchor = DamperAnchor::kIntent;
  // The follower the output moves over to while the spring lags behind an
  // intended motion (virtual_camera.h), 1/s^2; at most k: none.
  double k_follow = 8.0;
};

// The four axes of a Similarity path together.
class SpringDamperPath {
 public:
  void reset(const Similarity& start);
  // Starts at rest at `position` while the path is at `path` and the
  // guide's lead at `lead`.
  void start(const Similarity& position, const Similarity& path,
             const Similarity& lead);
  Similarity advance(const Similarity& path, double dt,
                     const SpringSettings& settings) {
    return advance(path, path, dt, settings);
  }
  // kIntent's guide follows `lead` instead of `path` (see SpringDamperAxis).
  Similarity advance(const Similarity& path, const Similarity& lead,
                     double dt, const SpringSettings& settings);
  bool started() const { return started_; }
  Similarity position() const;
  Similarity velocity() const;  // per axis, per second
  // Each axis' state the share given by `weights` (same fields) of the way
  // to `other`'s.
  void pull_towards(const SpringDamperPath& other, const Similarity& weights);

 private:
  SpringDamperAxis x_, y_, angle_, scale_;
  Similarity last_path_, last_lead_;
  bool started_ = false;
};

// Largest spring constant the element accepts; the integrator is tested
// there.
constexpr double kMaxSpringConstant = 1000.0;

}  // namespace stableflow
