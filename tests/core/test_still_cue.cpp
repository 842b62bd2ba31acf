// The still camera cue on scripted estimates: what each frame's tracks
// showed, and when the cue must hold and let go by its documented rule.
#include "check.h"
#include "stableflow/still_camera_cue.h"

using namespace stableflow;

namespace {

// A frame's estimate with `still` of its 100 tracks still, in `cells`.
MotionEstimate frame_with(int still, int cells) {
  MotionEstimate e;
  e.features = 100;
  e.still = still;
  e.still_cells = cells;
  return e;
}

// The frame (1-based) at which the cue first says still, or 0.
int held_after(StillCameraCue& cue, const MotionEstimate& e, int frames) {
  for (int i = 1; i <= frames; ++i)
    if (cue.update(e)) return i;
  return 0;
}

}  // namespace

TEST(a_still_background_holds_after_the_window) {
  StillCameraCue cue;
  const int at = held_after(cue, frame_with(40, 9), 100);
  std::printf("  held at frame %d\n", at);
  CHECK(at == StillCueSettings().window);
}

// The far scene ahead of a car driving straight: a still group, in 3 cells.
TEST(a_still_group_in_a_corner_of_the_view_never_holds) {
  StillCameraCue cue;
  CHECK(held_after(cue, frame_with(40, 3), 300) == 0);
}

// Too few still tracks, or too small a share of them, are no background.
TEST(a_few_still_tracks_never_hold) {
  StillCameraCue cue;
  CHECK(held_after(cue, frame_with(5, 5), 300) == 0);
  CHECK(held_after(cue, frame_with(9, 6), 300) == 0);  // 9% of the tracks
}

// Held, an object hides the background but 12 still tracks in 2 cells: the
// cue stays; then nothing is still: it lets go once under half of the last
// 10 frames showed a still group (the 6th frame).
TEST(a_hidden_background_keeps_the_hold_and_motion_ends_it) {
  StillCameraCue cue;
  held_after(cue, frame_with(40, 9), 100);
  CHECK(cue.still());
  bool kept = true;
  for (int i = 0; i < 100; ++i) kept = kept && cue.update(frame_with(12, 2));
  CHECK(kept);
  int released = 0;
  for (int i = 1; i <= 20 && !released; ++i)
    if (!cue.update(frame_with(0, 0))) released = i;
  std::printf("  released at the %d-th moving frame\n", released);
  CHECK(released == 6);
  // And it holds again only after a whole window of still background.
  CHECK(held_after(cue, frame_with(40, 9), 100) == StillCueSettings().window);
}

TEST_MAIN()
