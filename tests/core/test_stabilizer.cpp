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

// Every result of a 160x90 stream whose frames move by `motions`, pushed at
// 30 fps, the drained ones included.
std::vector<FrameResult> stabilize_scripted(std::vector<Similarity> motions,
                                            const StabilizerSettings& s = {}) {
  const size_t frames = motions.size();
  Stabilizer stab(160, 90, s,
                  std::make_unique<ScriptedEstimator>(std::move(motions)));
  std::vector<FrameResult> out;
  for (size_t i = 0; i < frames; ++i) {
    stab.push(blank_input(), i / 30.0);
    while (auto r = stab.pop()) out.push_back(*r);
  }
  while (auto r = stab.pop(true)) out.push_back(*r);
  return out;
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

TEST(the_virtual_camera_starts_at_the_mean_of_the_first_frames) {
  // The first frame is shaken 10 px to the right of where the camera then
  // stays: starting on it would hold that offset and let it go only slowly.
  std::vector<Similarity> motions(60);
  motions[1] = Similarity{-10, 0, 0, 0};
  const std::vector<FrameResult> out = stabilize_scripted(motions);
  CHECK(out.size() == 60);
  // Gaussian weights over offsets 0..7 at sigma 6: frame 0 holds about a
  // sixth of them, so the start is about 10 / 6 px from the steady path.
  const double start = out[0].physics_path.dx;
  CHECK(start > -10.0 + 1.0 && start < -10.0 + 2.5);
  for (const FrameResult& r : out) CHECK(std::isfinite(r.physics_path.dx));
}

TEST(a_stream_shorter_than_half_a_window_still_starts_and_drains) {
  StabilizerSettings s;
  Stabilizer stab(160, 90, s,
                  std::make_unique<ScriptedEstimator>(
                      std::vector<Similarity>(3, Similarity{2, 0, 0, 0})));
  for (int i = 0; i < 3; ++i) stab.push(blank_input(), i / 30.0);
  CHECK(!stab.pop());
  int out = 0;
  while (auto r = stab.pop(true)) {
    CHECK(std::isfinite(r->correction.dx));
    ++out;
  }
  CHECK(out == 3);
}

TEST(the_guide_sees_a_pan_coming_through_the_window) {
  // A pan of 20 px/s from frame 30.  The spring's guide follows the path
  // a half window ahead, so the virtual camera lags the pan less than the
  // same spring whose guide follows the (Gaussian-smoothed) path itself.
  const int frames = 90, start = 30;
  std::vector<Similarity> motions(frames);
  for (int i = start + 1; i < frames; ++i) motions[i].dx = 20.0 / 30.0;
  const StabilizerSettings s;
  const std::vector<FrameResult> out = stabilize_scripted(motions, s);
  CHECK(out.size() == static_cast<size_t>(frames));
  if (out.size() != static_cast<size_t>(frames)) return;

  SpringDamperPath without_lead;
  double worst_lag = 0.0, worst_lag_without = 0.0;
  for (int i = 0; i < frames; ++i) {
    const Similarity smoothed = out[i].smoothed_path;
    const Similarity x = i == 0 ? (without_lead.start(smoothed, smoothed, smoothed), smoothed)
                                : without_lead.advance(smoothed, 1.0 / 30.0, s.spring);
    worst_lag = std::max(worst_lag, out[i].measured_path.dx - out[i].physics_path.dx);
    worst_lag_without = std::max(worst_lag_without, out[i].measured_path.dx - x.dx);
  }
  CHECK(worst_lag_without > 5.0);  // the pan is a real test
  CHECK_LT(worst_lag, 0.85 * worst_lag_without);
}

TEST_MAIN()
