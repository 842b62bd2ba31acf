// Time between frames, from timestamps when they can be trusted.
#pragma once

#include <optional>

namespace stableflow {

// The physics runs in seconds.  Each frame's step comes from its timestamp;
// when that is missing, repeated, backwards, or a gap of more than
// kMaxStepSeconds (a stall, a seek the caller did not flag), the nominal
// frame duration is used instead, and when there is none either, 1/30 s.
class FrameClock {
 public:
  static constexpr double kFallbackStep = 1.0 / 30.0;
  static constexpr double kMaxStepSeconds = 1.0;

  void set_nominal_step(std::optional<double> seconds) { nominal_ = seconds; }
  std::optional<double> nominal_step() const { return nominal_; }
  void reset() { last_.reset(); }
  // Returns the step to the frame at `timestamp` (seconds, if known).
  double step(std::optional<double> timestamp);

 private:
  double fallback() const;
  std::optional<double> nominal_;
  std::optional<double> last_;
};

}  // namespace stableflow
