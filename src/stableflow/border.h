// Bounds on the correction, and the zoom that hides the borders it opens.
#pragma once

#include "types.h"

namespace stableflow {

struct CorrectionLimits {
  double shift_x = 0.0;    // pixels
  double shift_y = 0.0;    // pixels
  double angle = 0.0;      // radians
  double log_scale = 0.0;  // natural log
};

// max_shift below 1 is a fraction of the frame's width (x) and height (y);
// 1 and above is in pixels.  The scale correction (similarity model only) is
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

}  // namespace stableflow
