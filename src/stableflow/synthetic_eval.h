// Stabilizes a synthetic clip with known shake and scores what is left.
#pragma once

#include <opencv2/core.hpp>

#include "noise.h"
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
  bool moving_object = false;  // a textured square crossing the frame
  double object_side = 1.0 / 3;  // its side, as a share of the frame height
  NoiseSettings noise;         // added to every frame after the shake
};

// Renders the clip's frames: the intended pan, the shake, the object and
// the noise, each known.
class SyntheticVideo {
 public:
  // `scene`: a gray image to pan over, large enough or it is tiled; empty
  // for a generated texture.
  explicit SyntheticVideo(const SyntheticClip& clip, cv::Mat scene = {});
  int frames() const { return static_cast<int>(pan_.size()); }
  // Renders frame i into `frame` (gray) and returns the shake applied to it.
  Similarity render(int i, cv::Mat& frame) const;
  // The intended camera motion at frame i (the pan), in pixels.
  double pan_at(int i) const { return pan_[i]; }

 private:
  SyntheticClip clip_;
  cv::Mat scene_, object_;
  ShakeGenerator shake_;
  std::vector<double> pan_;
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
  // How far the slow part moves after the first 2 s, largest minus
  // smallest, x or y: slow sway left in, or a lag, but not the offset a
  // stabilizer starts with (a constant offset is no motion).
  double wander_in_px = 0.0;
  double wander_out_px = 0.0;
  double zoom = 1.0;      // largest zoom the border policy used
  double cropping = 1.0;  // mean over frames of 1 / zoom
  double uncovered = 0.0; // mean share of the output with no input pixel
  double reduction_px() const { return 1.0 - jitter_out_px / jitter_in_px; }
  double reduction_deg() const {
    return 1.0 - jitter_out_deg / jitter_in_deg;
  }
};

SyntheticScore run_synthetic(const SyntheticClip& clip,
                             const StabilizerSettings& settings);

}  // namespace stableflow
