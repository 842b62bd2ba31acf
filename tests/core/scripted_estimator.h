// A motion estimator that replays a list of motions instead of looking at
// pixels, for tests of what the stabilizer does with a known path.
#pragma once

#include <utility>
#include <vector>

#include "stableflow/motion_estimator.h"

class ScriptedEstimator final : public stableflow::MotionEstimator {
 public:
  // motions[i] is the motion into frame i; frame 0 has none.
  explicit ScriptedEstimator(std::vector<stableflow::Similarity> motions)
      : motions_(std::move(motions)) {}
  stableflow::MotionEstimate estimate(const cv::Mat&) override {
    stableflow::MotionEstimate e;
    if (next_ > 0 && next_ < motions_.size()) {
      e.motion = motions_[next_];
      e.valid = true;
      e.inliers = 100;
    }
    ++next_;
    return e;
  }
  void reset() override { next_ = 0; }

 private:
  std::vector<stableflow::Similarity> motions_;
  size_t next_ = 0;
};
