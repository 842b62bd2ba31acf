#include "frame_clock.h"

#include <cmath>

namespace stableflow {

double FrameClock::fallback() const {
  if (nominal_ && *nominal_ > 0.0 && std::isfinite(*nominal_)) return *nominal_;
  return kFallbackStep;
}

double FrameClock::step(std::optional<double> timestamp) {
  double dt = fallback();
  if (timestamp && std::isfinite(*timestamp)) {
    if (last_) {
      const double measured = *timestamp - *last_;
      if (measured > 0.0 && measured <= kMaxStepSeconds) dt = measured;
    }
    // Keep the newest timestamp even when it went backwards, so that one bad
    // timestamp costs one fallback step and not every step after it.
    last_ = timestamp;
  }
  return dt;
}

}  // namespace stableflow
