// The final path: the smoothing spring and the follower it hands over to
// while it lags behind an intended motion.
#include <cmath>
#include <functional>
#include <vector>

#include "check.h"
#include "stableflow/virtual_camera.h"

using namespace stableflow;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFps = 30.0;

// Hand shake on one axis: three tones between 1.3 and 7 Hz, RMS 3 px.
double shake(double t) {
  return 2.4 * std::sin(2 * kPi * 1.3 * t) + 2.4 * std::sin(2 * kPi * 3.1 * t + 1) +
         2.4 * std::sin(2 * kPi * 7.0 * t + 2);
}

// A pan at `speed` px/s from 2 s to 6 s, eased in and out over half a
// second (the velocity a raised cosine), as the synthetic clips do.
double pan(double t, double speed) {
  constexpr double start = 2.0, stop = 6.0, ease = 0.5;
  // The distance covered u of the way through an ease, in units of
  // speed * ease: the integral of 0.5 (1 - cos(pi u)).
  auto eased = [](double u) { return 0.5 * (u - std::sin(kPi * u) / kPi); };
  if (t < start) return 0.0;
  if (t < start + ease) return speed * ease * eased((t - start) / ease);
  const double after_ease_in = speed * ease * 0.5;
  if (t < stop - ease) return after_ease_in + speed * (t - start - ease);
  const double before_ease_out = after_ease_in + speed * (stop - start - 2 * ease);
  if (t < stop)
    return before_ease_out + speed * ease * (0.5 - eased((stop - t) / ease));
  return before_ease_out + speed * ease * 0.5;
}

// The path with only its slowest shake tone left.
double slow_part(double t, double speed) {
  return pan(t, speed) + 2.4 * std::sin(2 * kPi * 1.3 * t);
}

struct Run {
  std::vector<double> out, intended, weight;
};

// One axis of the camera through VirtualCamera as the stabilizer drives it:
// the spring's target is the measured path without its fastest shake (what
// the Gaussian leaves), the guide's lead that target 7 frames later; the
// settings at each time from `settings_at`.
Run run(double speed, const std::function<SpringSettings(double)>& settings_at,
        double seconds = 14.0) {
  Run r;
  VirtualCamera camera;
  const int n = static_cast<int>(seconds * kFps);
  for (int i = 0; i < n; ++i) {
    const double t = i / kFps;
    const Similarity p{pan(t, speed) + shake(t), 0, 0, 0};
    const Similarity target{slow_part(t, speed), 0, 0, 0};
    const Similarity lead{slow_part(t + 7 / kFps, speed), 0, 0, 0};
    if (i == 0) camera.start(target, target, lead);
    const Similarity x =
        i == 0 ? target
               : camera.advance(target, lead, p, 1 / kFps, settings_at(t));
    r.out.push_back(x.dx);
    r.intended.push_back(pan(t, speed));
    r.weight.push_back(camera.weights().dx);
  }
  return r;
}

Run run(double speed, const SpringSettings& s) {
  return run(speed, [s](double) { return s; });
}

SpringSettings without_follower() {
  SpringSettings s;
  s.k_follow = 0.0;
  return s;
}

// The largest distance between output and intent, averaged over 1 s (the
// lag, not the shake left in), from `from` seconds on.
double largest_lag(const Run& r, double from) {
  double worst = 0.0;
  for (size_t i = static_cast<size_t>(from * kFps) + 15; i + 15 < r.out.size();
       ++i) {
    double sum = 0.0;
    for (size_t j = i - 15; j <= i + 15; ++j) sum += r.out[j] - r.intended[j];
    worst = std::fmax(worst, std::fabs(sum / 31));
  }
  return worst;
}

}  // namespace

TEST(shake_level_is_the_rms_of_the_residual_from_the_first_frame) {
  ShakeLevel level;
  CHECK(level.rms().dx == 0.0);
  // A square wave of amplitude 2: RMS 2 whatever the averaging.
  for (int i = 0; i < 5; ++i) {
    level.add({i % 2 ? 2.0 : -2.0, 1.0, 0.01, 0.0}, 1 / kFps);
    CHECK_NEAR(level.rms().dx, 2.0, 1e-9);
    CHECK_NEAR(level.rms().dy, 1.0, 1e-9);
    CHECK_NEAR(level.rms().angle, 0.01, 1e-12);
  }
  // A larger shake shows within a few seconds (time constant 2 s).
  for (int i = 0; i < 6 * kFps; ++i) level.add({4.0, 0, 0, 0}, 1 / kFps);
  CHECK(level.rms().dx > 3.8 && level.rms().dx < 4.0);
  // Non-finite residuals and non-positive steps are ignored.
  level.add({NAN, 0, 0, 0}, 1 / kFps);
  level.add({100.0, 0, 0, 0}, 0.0);
  CHECK(level.rms().dx > 3.8 && level.rms().dx < 4.0);
}

TEST(follow_weight_is_a_smooth_step_between_0_3_and_0_9_of_the_shake) {
  CHECK(follow_weight(0.0, 0.0, 0.0) == 0.0);
  CHECK(follow_weight(10.0, 10.29, 1.0) == 0.0);
  CHECK(follow_weight(10.0, 9.71, 1.0) == 0.0);
  CHECK_NEAR(follow_weight(0.0, 0.6, 1.0), 0.5, 1e-12);
  CHECK_NEAR(follow_weight(0.0, -1.2, 2.0), 0.5, 1e-12);
  CHECK(follow_weight(0.0, 0.91, 1.0) == 1.0);
  CHECK(follow_weight(0.0, 1e-3, 0.0) == 1.0);  // no shake: any gap is motion
  double last = 0.0;
  for (double gap = 0.0; gap < 1.0; gap += 0.01) {
    const double w = follow_weight(0.0, gap, 1.0);
    CHECK(w >= last);
    CHECK_LT(w - last, 0.04);  // continuous: small steps, no jump
    last = w;
  }
}

TEST(without_a_follower_the_camera_is_the_smoothing_spring) {
  const SpringSettings s = without_follower();
  CHECK(!has_follower(s));
  VirtualCamera camera;
  SpringDamperPath spring;
  const Similarity start{1, 2, 0.01, 0};
  camera.start(start, start, start);
  spring.start(start, start, start);
  for (int i = 1; i < 200; ++i) {
    const double t = i / kFps;
    const Similarity p{pan(t, 40) + shake(t), shake(t + 1), 0.01 * shake(t), 0};
    const Similarity a = camera.advance(p, p, p, 1 / kFps, s);
    const Similarity b = spring.advance(p, p, 1 / kFps, s);
    CHECK(a.dx == b.dx && a.dy == b.dy && a.angle == b.angle);
  }
}

TEST(a_shaken_still_camera_stays_on_the_smoothing_spring) {
  const Run with = run(0.0, SpringSettings());
  const Run without = run(0.0, without_follower());
  double largest_weight = 0.0, largest_gap = 0.0;
  for (size_t i = 0; i < with.out.size(); ++i) {
    largest_weight = std::fmax(largest_weight, with.weight[i]);
    largest_gap = std::fmax(largest_gap, std::fabs(with.out[i] - without.out[i]));
  }
  std::printf("  still: largest weight %.3f, largest gap %.3f px\n",
              largest_weight, largest_gap);
  CHECK_LT(largest_weight, 0.05);
  CHECK_LT(largest_gap, 0.05);
}

TEST(a_pan_is_followed_and_its_stop_has_no_rubber_band) {
  const Run with = run(20.0, SpringSettings());
  const Run without = run(20.0, without_follower());
  const double lag_with = largest_lag(with, 1.5);
  const double lag_without = largest_lag(without, 1.5);
  // After the stop (6 s) the smoothing spring alone is still catching up.
  const double after_with = largest_lag(with, 6.5);
  const double after_without = largest_lag(without, 6.5);
  std::printf("  20 px/s pan: lag %.2f px (%.2f without the follower), "
              "after the stop %.2f px (%.2f)\n",
              lag_with, lag_without, after_with, after_without);
  CHECK_LT(lag_with, 0.5 * lag_without);
  CHECK_LT(after_with, 0.5 * after_without);
  // The follower hands back once the smoothing spring has caught up (within
  // 8 s of the stop: its own slow catch-up, which the output no longer shows).
  CHECK_LT(with.weight.back(), 0.05);
}

TEST(the_smoothing_spring_is_held_on_the_follower_to_the_end_of_a_pan) {
  // Once a pan stops, the smoothing spring is let go only when its
  // velocity agrees with the follower's: let go earlier, at the pan's
  // speed, it runs on past the stop before its soft spring brings it back.
  // Some running on is the follower's own (a spring that follows a ramp
  // without lag overshoots its end by about the lag it had at its start);
  // the bounds lie between the figures with the look ahead (3.61 and
  // 9.89 px) and without it (3.83 and 10.43).
  const struct {
    double speed, bound;
  } pans[] = {{20.0, 3.7}, {60.0, 10.1}};
  for (const auto& pan : pans) {
    const Run r = run(pan.speed, SpringSettings());
    double run_on = 0.0;  // the farthest ahead of the intent, 1 s average
    for (size_t i = static_cast<size_t>(6.0 * kFps); i + 15 < r.out.size(); ++i) {
      double sum = 0.0;
      for (size_t j = i - 15; j <= i + 15; ++j) sum += r.out[j] - r.intended[j];
      run_on = std::fmax(run_on, sum / 31);
    }
    std::printf("  %.0f px/s pan: runs on %.2f px past its stop\n", pan.speed,
                run_on);
    CHECK_LT(run_on, pan.bound);
  }
}

TEST(the_follower_waits_for_the_first_seconds_after_a_start) {
  // A fast pan from the first frame, shaken: during the first 2/3 s the
  // output is the smoothing spring's, whatever the gap; by 3 s it has
  // caught up far closer than the spring alone.
  const SpringSettings s;
  const Similarity zero;
  VirtualCamera with, without;
  with.start(zero, zero, zero);
  without.start(zero, zero, zero);
  Similarity a, b;
  for (int i = 1; i <= 90; ++i) {
    const double t = i / kFps;
    const Similarity target{100.0 * t, 0, 0, 0};
    const Similarity measured{100.0 * t + shake(t), 0, 0, 0};
    a = with.advance(target, target, measured, 1 / kFps, s);
    b = without.advance(target, target, measured, 1 / kFps, without_follower());
    if (i < 20) CHECK(with.weights().dx == 0.0);
    if (i < 20) CHECK(a.dx == b.dx);
  }
  const double lag_with = 300.0 - a.dx, lag_without = 300.0 - b.dx;
  std::printf("  lag 3 s into a 100 px/s pan: %.1f px (%.1f alone)\n",
              lag_with, lag_without);
  CHECK_LT(lag_with, 0.5 * lag_without);
  // Held weights stay as they were.
  const double held = with.weights().dx;
  const Similarity p{0, 0, 0, 0};
  with.advance(p, p, p, 1 / kFps, s, true);
  CHECK(with.weights().dx == held);
}

// The largest change of the per-frame motion of the x output on a shaken
// 40 px/s pan, the follower off from `off` to `on` seconds.
double largest_change_of_motion(double off, double on) {
  const Run r = run(
      40.0,
      [=](double t) {
        return t >= off && t < on ? without_follower() : SpringSettings();
      },
      9.0);
  double largest = 0.0;
  for (size_t i = 2; i < r.out.size(); ++i)
    largest = std::fmax(largest, std::fabs((r.out[i] - r.out[i - 1]) -
                                           (r.out[i - 1] - r.out[i - 2])));
  return largest;
}

TEST(turning_the_follower_off_and_on_while_it_leads_moves_nothing_abruptly) {
  // Off while it leads (3 s) and on again (3.5 s), as a property change
  // while playing would. Coming back, the follower catches up the lag the
  // spring alone built meanwhile, as at the start of a pan (measured: the
  // per-frame motion changes by up to 0.87 px, 0.40 px untouched); taking
  // up at once a gap left from before the switch changed it by 13 px.
  const double untouched = largest_change_of_motion(100.0, 100.0);
  const double toggled = largest_change_of_motion(3.0, 3.5);
  std::printf("  largest change of the per-frame motion: %.3f px (%.3f "
              "untouched)\n", toggled, untouched);
  CHECK_LT(untouched, 1.0);
  CHECK_LT(toggled, 2.0);
}

TEST_MAIN()
