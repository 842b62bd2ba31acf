// The composed stabilizer: delay, draining, reset, and shake removal on a
// synthetic scene with known truth.
#include <cmath>
#include <memory>
#include <vector>

#include "check.h"
#include "scripted_estimator.h"
#include "stableflow/shake.h"
#include "stableflow/stabilizer.h"
#include "stableflow/synthetic_scene.h"
#include "stableflow/warper.h"

using namespace stableflow;

namespace {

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

TEST(the_tripod_mode_follows_only_a_lasting_change_of_aim) {
  // Still for 2 s, then the camera is turned 4 px (over 5 frames) and
  // stays: the tripod holds the old view at first and settles on the new
  // one within about 10 s (a critically damped spring at 0.5 rad/s leaves
  // 4% of a step after 10 s).
  const int frames = 30 * 16, step_at = 60;
  std::vector<Similarity> motions(frames);
  for (int i = step_at; i < step_at + 5; ++i) motions[i].dx = 0.8;
  StabilizerSettings s;
  s.tripod = true;
  const std::vector<FrameResult> out = stabilize_scripted(motions, s);
  CHECK(out.size() == static_cast<size_t>(frames));
  if (out.size() != static_cast<size_t>(frames)) return;
  const auto moved = [&](int i) { return out[i].physics_path.dx; };
  std::printf("  tripod after a 4 px turn: %.2f px followed after 0.5 s, "
              "%.2f after 2 s, %.2f after 10 s\n",
              moved(step_at + 15), moved(step_at + 60), moved(step_at + 300));
  CHECK_LT(std::fabs(moved(step_at - 8)), 0.01);  // still before (and its window)
  CHECK_LT(moved(step_at + 15), 0.4);             // held at first
  CHECK(moved(step_at + 300) > 3.6);              // settled within 10 s
  CHECK_LT(moved(frames - 1), 4.05);              // and no overshoot
  for (const FrameResult& r : out) CHECK(std::isfinite(r.correction.dx));
}

TEST(turning_the_tripod_mode_on_and_off_while_playing_moves_nothing_abruptly) {
  // A pan at 20 px/s (0.67 px a frame) throughout; the tripod goes on at
  // 2 s and off at 4 s (settings apply to the frames popped after, 7
  // frames later).
  const int frames = 30 * 7;
  std::vector<Similarity> motions(frames, Similarity{20.0 / 30.0, 0, 0, 0});
  Stabilizer stab(160, 90, StabilizerSettings(),
                  std::make_unique<ScriptedEstimator>(motions));
  std::vector<FrameResult> out;
  for (int i = 0; i < frames; ++i) {
    StabilizerSettings s;
    s.tripod = i >= 60 && i < 120;
    stab.update_settings(s);
    stab.push(blank_input(), i / 30.0);
    while (auto r = stab.pop()) out.push_back(*r);
  }
  while (auto r = stab.pop(true)) out.push_back(*r);
  CHECK(out.size() == static_cast<size_t>(frames));
  if (out.size() != static_cast<size_t>(frames)) return;
  const auto step = [&](int i) {
    return out[i].physics_path.dx - out[i - 1].physics_path.dx;
  };
  // On: the camera's position and velocity carry over and the rest damper
  // slows it down, a little each frame.
  double worst_change = 0.0, slowest = 1.0;
  for (int i = 45; i < 110; ++i) {
    worst_change = std::max(worst_change, std::fabs(step(i) - step(i - 1)));
    slowest = std::min(slowest, step(i));
  }
  // Off: the view, left 23 px behind by the pan, is brought back onto it
  // by the follower (a gap far above the shake, none here, is intent)
  // within 3 s, at no more than about three times the pan's speed.
  double largest_step = 0.0;
  for (int i = 110; i < frames; ++i) largest_step = std::max(largest_step, step(i));
  const auto behind = [&](int i) {
    return out[i].measured_path.dx - out[i].physics_path.dx;
  };
  const double behind_at_off = behind(113), behind_after = behind(frames - 1);
  std::printf("  tripod on: step changes by %.3f px at most, slows to %.2f; "
              "off: %.2f px behind, steps up to %.2f px, %.2f px behind "
              "3.2 s after\n",
              worst_change, slowest, behind_at_off, largest_step, behind_after);
  // Measured 0.115 px: the 0.67 px step is taken away over about 2 s.
  CHECK_LT(worst_change, 0.15);
  CHECK_LT(slowest, 0.3);  // the tripod did hold against the pan
  CHECK(behind_at_off > 10.0);
  CHECK_LT(largest_step, 3.0);
  CHECK_LT(std::fabs(behind_after), 0.15 * behind_at_off);
}

// The live plan's span: the frames held (radius + 1) and as many more as
// make 1.25 s at the stream's nominal rate, whatever the timestamps say.
namespace {

size_t span_at(double nominal_step, double timestamp_step, int window,
               std::vector<size_t>* drained = nullptr) {
  StabilizerSettings s;
  s.smoother = Smoother::kPlan;
  s.window = window;
  Stabilizer stab(160, 90, s,
                  std::make_unique<ScriptedEstimator>(
                      std::vector<Similarity>(200, Similarity{0.5, 0, 0, 0})));
  if (nominal_step > 0) stab.set_nominal_frame_duration(nominal_step);
  size_t span = 0;
  bool same = true;
  for (int i = 0; i < 200; ++i) {
    stab.push(blank_input(), i * timestamp_step);
    // From the second window on: the first frame's step is a guess.
    if (stab.pop() && i > window + 2) {
      same = same && (span == 0 || stab.plan_span() == span);
      span = stab.plan_span();
    }
  }
  CHECK(same);
  while (stab.pop(true))
    if (drained) drained->push_back(stab.plan_span());
  return span;
}

}  // namespace

TEST(the_live_plan_spans_a_second_and_a_quarter_at_the_nominal_rate) {
  // Window 7 at 30 fps: 4 frames held, 37.5 - 3 -> 35 beyond.
  CHECK(span_at(1.0 / 30, 1.0 / 30, 7) == 4 + 35);
  // A burst stamped a microsecond apart, or a stream at 15 fps stamped as
  // such: the nominal rate decides.
  CHECK(span_at(1.0 / 30, 1e-6, 7) == 4 + 35);
  CHECK(span_at(1.0 / 15, 1.0 / 15, 7) == 4 + 16);  // 18.75 - 3
  // Without a nominal rate the timestamps', bounded at 240 fps.
  CHECK(span_at(0, 1.0 / 30, 7) == 4 + 35);
  CHECK(span_at(0, 1e-6, 7) == 4 + 297);  // 300 - 3
  // A look-ahead of 1.25 s or more plans over what it holds alone.
  CHECK(span_at(1.0 / 30, 1.0 / 30, 121) == 61);
  // Draining, the plan ends where the stream does.
  std::vector<size_t> drained;
  span_at(1.0 / 30, 1.0 / 30, 7, &drained);
  CHECK(drained == std::vector<size_t>({3, 2, 1}));
}

TEST_MAIN()
