// Stabilizes a synthetic clip with known shake and scores what is left.
#pragma once

#include "shake.h"
#include "stabilizer.h"

namespace stableflow {

// A camera panning over a textured scene (still for 2 s, eased start,
// steady pan, eased stop at 80% of the clip, still), shaken by `shake`.
struct SyntheticClip {
  int width = 640;
  int height = 360;
  double fps = 30.0;
  double seconds = 10.0;
  double pan_speed = 20.0;  // pixels a second
  ShakeSettings shake;
};

// The output's deviation from the intended path is exact here, because the
// shake and the correction are both known: E_t = correction_t after
// shake_t.  Its part above about 1 Hz (E minus its centred 1 s moving
// average) is the residual jitter; the moving average is the drift from the
// intended path (the lag of a pan, for instance).
struct SyntheticScore {
  int frames_in = 0;
  int frames_out = 0;
  double jitter_in_px = 0.0;  // RMS, x and y together
  double jitter_out_px = 0.0;
  double jitter_in_deg = 0.0;
  double jitter_out_deg = 0.0;
  double drift_max_px = 0.0;  // largest slow deviation from the intent
  double drift_max_deg = 0.0;
  double zoom = 1.0;
  double reduction_px() const { return 1.0 - jitter_out_px / jitter_in_px; }
  double reduction_deg() const {
    return 1.0 - jitter_out_deg / jitter_in_deg;
  }
};

SyntheticScore run_synthetic(const SyntheticClip& clip,
                             const StabilizerSettings& settings);

}  // namespace stableflow
