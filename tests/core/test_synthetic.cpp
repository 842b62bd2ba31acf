// End to end on the core, at the element's defaults: band-limited hand
// shake (1-12 Hz, peaks of 15 px and 1.5 degrees at 640x360) over a slow,
// eased pan.  At least 75% of the jitter must go, no frame may be lost, and
// the pan must be followed.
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

TEST_MAIN()
