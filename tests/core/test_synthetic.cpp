// End to end on the core, at the element's defaults: band-limited hand
// shake (1-12 Hz, peaks of 15 px and 1.5 degrees at 640x360) over a slow,
// eased pan.  At least 75% of the jitter must go, no frame may be lost, and
// the pan must be followed.
#include <utility>

#include "check.h"
#include "stableflow/synthetic_eval.h"

using namespace stableflow;

TEST(hand_shake_over_a_slow_pan_loses_three_quarters_of_its_jitter) {
  SyntheticClip clip;
  clip.shake.translation = 15.0 / 3;  // RMS; the generator clips at 3x
  clip.shake.rotation = 1.5 / 3;
  for (std::uint64_t seed : {1, 2}) {
    clip.shake.seed = seed;
    const SyntheticScore r = run_synthetic(clip, StabilizerSettings());
    std::printf("  seed %d: jitter %.3f -> %.3f px, %.4f -> %.4f deg, "
                "drift %.2f px\n", static_cast<int>(seed), r.jitter_in_px,
                r.jitter_out_px, r.jitter_in_deg, r.jitter_out_deg,
                r.drift_max_px);
    CHECK(r.frames_out == r.frames_in);
    CHECK(r.reduction_px() >= 0.75);
    CHECK(r.reduction_deg() >= 0.75);
    CHECK_LT(r.drift_max_px, 10.0);
  }
}

// The follower (k-follow) on the same clips as the smoothing spring alone:
// at the thesis' k, a pan followed closer at 20 and 60 px/s and a merely
// shaken still camera left as it was; at the defaults (a softer spring,
// which the follower lets smooth more), everything steadier than the
// thesis' k alone and pans followed closer.
SyntheticScore score_at(double pan_speed, double k, double k_follow) {
  SyntheticClip clip;
  clip.shake.translation = 15.0 / 3;
  clip.shake.rotation = 1.5 / 3;
  clip.pan_speed = pan_speed;
  StabilizerSettings s;
  if (k > 0) s.spring.k = s.spring.k_rotation = k;
  if (k_follow >= 0) s.spring.k_follow = k_follow;
  const SyntheticScore r = run_synthetic(clip, s);
  CHECK(r.frames_out == r.frames_in);
  return r;
}

TEST(the_follower_keeps_pans_close_and_leaves_a_still_camera_alone) {
  for (double speed : {0.0, 20.0, 60.0}) {
    const SyntheticScore with = score_at(speed, 1.9, -1);
    const SyntheticScore without = score_at(speed, 1.9, 0.0);
    std::printf("  k 1.9, %2.0f px/s: jitter %.3f px (%.3f alone), drift "
                "%.2f px (%.2f)\n", speed, with.jitter_out_px,
                without.jitter_out_px, with.drift_max_px, without.drift_max_px);
    if (speed == 0.0) {
      CHECK_LT(with.jitter_out_px, without.jitter_out_px * 1.03);
      CHECK_LT(with.drift_max_px, without.drift_max_px + 0.1);
    } else {
      CHECK_LT(with.drift_max_px, 0.5 * without.drift_max_px);
    }
    if (speed == 60.0) CHECK_LT(with.jitter_out_px, without.jitter_out_px);
  }
}

TEST(the_defaults_are_steadier_than_the_thesis_spring_alone) {
  for (double speed : {0.0, 20.0, 60.0}) {
    const SyntheticScore now = score_at(speed, -1, -1);
    const SyntheticScore thesis_k = score_at(speed, 1.9, 0.0);
    std::printf("  defaults, %2.0f px/s: jitter %.3f px (%.3f at k 1.9 alone), "
                "drift %.2f px (%.2f)\n", speed, now.jitter_out_px,
                thesis_k.jitter_out_px, now.drift_max_px,
                thesis_k.drift_max_px);
    CHECK_LT(now.jitter_out_px, thesis_k.jitter_out_px);
    if (speed > 0.0) CHECK_LT(now.drift_max_px, 0.5 * thesis_k.drift_max_px);
  }
}

TEST(a_still_camera_gets_no_correction_to_speak_of) {
  SyntheticClip clip;
  clip.pan_speed = 0.0;
  clip.shake.translation = 0.0;
  clip.shake.rotation = 0.0;
  clip.seconds = 4.0;
  const SyntheticScore r = run_synthetic(clip, StabilizerSettings());
  CHECK(r.frames_out == r.frames_in);
  CHECK_LT(r.jitter_out_px, 0.05);
  CHECK_LT(r.drift_max_px, 0.1);
}

// A fixed camera watching an object the size of a quarter of the frame
// (side 0.7 of the height) cross it: the output must not move.
TEST(a_large_moving_object_adds_no_motion_to_a_fixed_camera) {
  SyntheticClip clip;
  clip.pan_speed = 0.0;
  clip.shake.translation = 0.0;
  clip.shake.rotation = 0.0;
  clip.moving_object = true;
  for (double side : {0.5, 0.7}) {
    clip.object_side = side;
    const SyntheticScore r = run_synthetic(clip, StabilizerSettings());
    std::printf("  object side %.1f: jitter %.3f px, drift %.2f px\n", side,
                r.jitter_out_px, r.drift_max_px);
    CHECK(r.frames_out == r.frames_in);
    CHECK_LT(r.jitter_out_px, 0.05);
    CHECK_LT(r.drift_max_px, 0.3);
  }
}

// The same object over a shaking camera: it costs no steadiness.
TEST(a_large_moving_object_keeps_the_shake_removed) {
  SyntheticClip still, with_object;
  still.pan_speed = with_object.pan_speed = 0.0;
  still.shake.translation = with_object.shake.translation = 15.0 / 3;
  still.shake.rotation = with_object.shake.rotation = 1.5 / 3;
  with_object.moving_object = true;
  with_object.object_side = 0.5;
  const SyntheticScore a = run_synthetic(still, StabilizerSettings());
  const SyntheticScore b = run_synthetic(with_object, StabilizerSettings());
  std::printf("  jitter %.3f px without the object, %.3f px with it\n",
              a.jitter_out_px, b.jitter_out_px);
  CHECK(b.frames_out == b.frames_in);
  CHECK_LT(b.jitter_out_px, a.jitter_out_px + 0.05);
  CHECK_LT(b.drift_max_px, a.drift_max_px + 0.5);
}

namespace {

// A fixed camera shaken in the band [low_hz, high_hz] with the benchmark's
// peaks (15 px, 1.5 degrees), stabilized at the defaults (first) and with
// the tripod mode (second).
std::pair<SyntheticScore, SyntheticScore> defaults_and_tripod(double low_hz,
                                                              double high_hz) {
  SyntheticClip clip;
  clip.pan_speed = 0.0;
  clip.shake.translation = 15.0 / 3;
  clip.shake.rotation = 1.5 / 3;
  clip.shake.low_hz = low_hz;
  clip.shake.high_hz = high_hz;
  StabilizerSettings tripod;
  tripod.tripod = true;
  return {run_synthetic(clip, StabilizerSettings()), run_synthetic(clip, tripod)};
}

}  // namespace

// A camera on a mast: sway between 0.2 and 1 Hz, which the defaults take
// for intended motion and follow; the tripod mode holds the view.
TEST(the_tripod_mode_holds_a_swaying_fixed_camera_still) {
  const auto [a, b] = defaults_and_tripod(0.2, 1.0);
  std::printf("  sway %.2f px slow, %.3f px fast; defaults %.2f px and "
              "%.3f px left, tripod %.2f and %.3f\n",
              a.wander_in_px, a.jitter_in_px, a.wander_out_px, a.jitter_out_px,
              b.wander_out_px, b.jitter_out_px);
  CHECK(b.frames_out == b.frames_in);
  // Measured: the defaults keep nearly all the sway (16.95 of 17.60 px of
  // slow range, 1.76 px above 1 Hz); the tripod 4.85 px (most of it its
  // slow settling from the start's guess) and 0.085 px.
  CHECK(a.wander_out_px > 0.8 * a.wander_in_px);  // the test means something
  CHECK_LT(b.wander_out_px, 0.35 * a.wander_in_px);
  CHECK_LT(b.jitter_out_px, 0.15);
  CHECK_LT(b.jitter_out_deg, 0.01);
}

// On hand shake over a fixed camera the tripod mode is at least as steady.
TEST(the_tripod_mode_keeps_hand_shake_removed) {
  const auto [a, b] = defaults_and_tripod(1.0, 12.0);
  std::printf("  still hand shake: %.3f px and %.4f deg left by the "
              "defaults, %.3f and %.4f by the tripod\n",
              a.jitter_out_px, a.jitter_out_deg, b.jitter_out_px,
              b.jitter_out_deg);
  CHECK(b.frames_out == b.frames_in);
  CHECK_LT(b.jitter_out_px, a.jitter_out_px);
  CHECK_LT(b.jitter_out_deg, a.jitter_out_deg);
}

// A walker's sway (0.5-2 Hz, peaks of 19 px: 3% of the width) over the
// hand shake and the pan: the plan over 2 s holds it within its crop,
// where the live physics, seeing 0.23 s ahead, follows much of it.
TEST(the_plan_removes_a_walking_sway_the_physics_follows) {
  SyntheticClip clip;
  clip.shake.translation = 15.0 / 3;
  clip.shake.rotation = 1.5 / 3;
  clip.shake.sway = 19.0;
  StabilizerSettings plan;
  plan.smoother = Smoother::kPlan;
  plan.window = 121;
  const SyntheticScore physics = run_synthetic(clip, StabilizerSettings());
  const SyntheticScore planned = run_synthetic(clip, plan);
  std::printf("  sway and shake %.3f px: physics %.3f px left (drift %.2f), "
              "plan %.3f px (drift %.2f), cropping %.3f\n",
              planned.jitter_in_px, physics.jitter_out_px,
              physics.drift_max_px, planned.jitter_out_px,
              planned.drift_max_px, planned.cropping);
  CHECK(planned.frames_out == planned.frames_in);
  // Measured: 2.16 px left by the physics, 0.43 px by the plan, 3.2 px of
  // drift (most of it the start), 0.893 of the frame kept.
  CHECK_LT(planned.jitter_out_px, 0.1 * planned.jitter_in_px);
  CHECK_LT(planned.jitter_out_px, 0.5 * physics.jitter_out_px);
  CHECK_LT(planned.drift_max_px, physics.drift_max_px);
  CHECK_LT(1.0 - plan.crop, planned.cropping);  // within the crop budget
}

TEST_MAIN()
