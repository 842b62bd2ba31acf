// Bounds on the correction, and the zoom that hides the borders it opens.
#pragma once

#include <cstddef>

#include "types.h"

namespace stableflow {

struct CorrectionLimits {
  double shift_x = 0.0;    // pixels
  double shift_y = 0.0;    // pixels
  double angle = 0.0;      // radians
  double log_scale = 0.0;  // natural log
};

// The physics' bound on the turn when none is given.
constexpr double kPhysicsMaxAngle = 2.0;  // degrees

// max_shift below 1 is a fraction of the frame's width (x) and height (y);
// 1 and above is in pixels; max_angle_degrees below 0 is kPhysicsMaxAngle.  The scale correction (similarity model only) is
// allowed as much as the horizontal shift fraction.
CorrectionLimits correction_limits(int width, int height, double max_shift,
                                   double max_angle_degrees,
                                   MotionModel model);

// Brings each parameter within its limit.  The curve is the identity up to
// half the limit and then bends smoothly towards it, so that a correction
// running into its bound slows down instead of stopping with a jerk.
Similarity bound_correction(const Similarity& c, const CorrectionLimits& l);

// The smallest zoom about the centre for which any correction within the
// limits leaves no uncovered pixel in a width x height frame.
double crop_zoom(const CorrectionLimits& l, int width, int height);

// The smallest zoom (at least 1) about the centre for which this one
// correction leaves no uncovered pixel; `ceiling` when none within it does.
double needed_zoom(const Similarity& correction, int width, int height,
                   double ceiling);

// The zoom of BorderMode::kZoom, frame after frame.  It is told what each of
// the next frames needs (needs[0] this frame, needs[j] the frame j ahead, as
// far as the stabilizer can see) and rises in a straight line to meet the
// largest of them just in time, so that it never jumps; when nothing ahead
// needs more, it relaxes towards what is needed with a time constant of
// `release_frames`, so that it does not breathe with every shake.
class AdaptiveZoom {
 public:
  explicit AdaptiveZoom(double release_frames = 30.0)
      : release_frames_(release_frames) {}
  double next(const double* needs, size_t count);
  void reset() { zoom_ = 1.0; }
  void start_at(double zoom) { zoom_ = zoom; }
  double zoom() const { return zoom_; }

 private:
  double release_frames_;
  double zoom_ = 1.0;
};

}  // namespace stableflow
