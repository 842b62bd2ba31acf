// The composed stabilizer: delay, draining, reset, and shake removal on a
// synthetic scene with known truth.
#include <cmath>
#include <memory>
#include <vector>

#include "check.h"
#include "stableflow/shake.h"
#include "stableflow/stabilizer.h"
#include "stableflow/synthetic_scene.h"
#include "stableflow/warper.h"

using namespace stableflow;

namespace {

// Replays a list of motions instead of looking at pixels.
class ScriptedEstimator final : public MotionEstimator {
 public:
  explicit ScriptedEstimator(std::vector<Similarity> motions)
      : motions_(std::move(motions)) {}
  MotionEstimate estimate(const cv::Mat&) override {
    MotionEstimate e;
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
  std::vector<Similarity> motions_;
  size_t next_ = 0;
};

AnalysisInput blank_input() {
  static const cv::Mat frame(90, 160, CV_8U, cv::Scalar(0));
  return {frame, PixelOrder::kGray};
}

}  // namespace

TEST(output_waits_for_half_a_window_then_one_per_frame) {
  StabilizerSettings s;
  s.window = 15;
  Stabilizer stab(160, 90, s,
                  std::make_unique<ScriptedEstimator>(
                      std::vector<Similarity>(100, Similarity{1, 0, 0, 0})));
  int out = 0;
  for (int i = 0; i < 7; ++i) {
    stab.push(blank_input(), i / 30.0);
    CHECK(!stab.pop());
  }
  for (int i = 7; i < 40; ++i) {
    stab.push(blank_input(), i / 30.0);
    const auto r = stab.pop();
    CHECK(r.has_value());
    if (r) CHECK(r->index == static_cast<std::uint64_t>(out));
    ++out;
    CHECK(!stab.pop());
  }
  // Draining returns the rest, in order.
  while (auto r = stab.pop(true)) {
    CHECK(r->index == static_cast<std::uint64_t>(out));
    ++out;
  }
  CHECK(out == 40);
}

TEST(window_of_one_adds_no_delay) {
  StabilizerSettings s;
  s.window = 1;
  Stabilizer stab(160, 90, s);
  stab.push(blank_input(), 0.0);
  CHECK(stab.pop().has_value());
  CHECK(stab.delay_frames() == 0);
}

TEST(reset_forgets_frames_and_path) {
  StabilizerSettings s;
  Stabilizer stab(160, 90, s,
                  std::make_unique<ScriptedEstimator>(
                      std::vector<Similarity>(100, Similarity{3, 0, 0, 0})));
  for (int i = 0; i < 10; ++i) stab.push(blank_input(), i / 30.0);
  stab.reset();
  CHECK(!stab.pop(true));
  stab.push(blank_input(), 0.0);
  const auto r = stab.pop(true);
  CHECK(r && r->index == 0);
  if (r) CHECK_NEAR(r->measured_path.dx, 0.0, 0);
}

TEST(unknown_motion_holds_the_path) {
  StabilizerSettings s;
  s.window = 1;
  Stabilizer stab(160, 90, s);  // real estimator on blank frames: no motion
  for (int i = 0; i < 5; ++i) {
    stab.push(blank_input(), i / 30.0);
    const auto r = stab.pop();
    CHECK(r && !r->estimate.valid);
    if (r) {
      CHECK_NEAR(r->measured_path.dx, 0.0, 0);
      CHECK_NEAR(r->correction.dx, 0.0, 0);
    }
  }
}

TEST(corrections_stay_finite_and_bounded_under_wild_motion) {
  std::vector<Similarity> wild;
  for (int i = 0; i < 200; ++i)
    wild.push_back({i % 2 ? 1e5 : -1e5, i % 3 ? 3e4 : -7e4, i % 2 ? 3.0 : -3.0, 0});
  StabilizerSettings s;
  s.spring.k = kMaxSpringConstant;
  Stabilizer stab(160, 90, s, std::make_unique<ScriptedEstimator>(wild));
  for (int i = 0; i < 200; ++i) {
    stab.push(blank_input(), i / 30.0);
    while (auto r = stab.pop()) {
      CHECK(std::isfinite(r->correction.dx) && std::isfinite(r->correction.angle));
      CHECK(std::fabs(r->correction.dx) <= s.max_shift * 160);
    }
  }
}

TEST_MAIN()
