// Tells a still camera from its frames' motion alone, so that without being
// told (StabilizerSettings::tripod) the stabilizer can measure it against
// its background while it stays still.
#pragma once

#include <cstddef>
#include <vector>

#include "types.h"

namespace stableflow {

struct StillCueSettings {
  // A frame shows a still group when at least this many of its tracks, and
  // this share of them, are still (what the fixed camera's estimator needs
  // to hold a view, and a background, not a speck of dirt on the lens) ...
  int min_still_tracks = 6;
  double min_still_share = 0.1;
  // ... and a still background when they lie in this many of the 12 cells
  // (MotionEstimate::still_cells): a third of the picture.  The far scene
  // ahead of a car driving straight is a still group, not a background.
  int min_background_cells = 4;
  // The camera is taken to be still once this share of the last `window`
  // frames showed a still background (half a second at 30 frames a second;
  // 25 frames held box.mp4 10 frames later, and it was followed meanwhile:
  // 0.012 px a frame of correction change against 0.008) ...
  int window = 15;
  double hold_share = 0.9;
  // ... and to move again once under `release_share` of the last
  // `release_window` frames show a still group: an object may hide most of
  // the background meanwhile.
  int release_window = 10;
  double release_share = 0.5;
};

// Takes each frame's estimate (MotionEstimate::still, see
// kStillTrackMotion, ::still_cells and ::features) and says whether the
// camera is still.  On the real clips measured, no handheld frame showed a
// still background, and a fixed camera with people passing nearly every
// frame (docs/algorithm.md, "A still camera, untold").
class StillCameraCue {
 public:
  explicit StillCameraCue(const StillCueSettings& settings = {});
  // Returns whether the camera is still, this frame included.
  bool update(const MotionEstimate& estimate);
  bool still() const { return still_; }
  void reset();

 private:
  enum Seen : unsigned char { kNothingStill, kStillGroup, kStillBackground };
  // Of the last `frames` frames, those that showed at least `least`.
  int frames_showing(Seen least, int frames) const;

  StillCueSettings settings_;
  std::vector<Seen> seen_;  // a ring of the last frames
  std::size_t next_ = 0;
  int frames_ = 0;          // frames seen, up to the ring's size
  bool still_ = false;
};

}  // namespace stableflow
