#include "still_camera_cue.h"

#include <algorithm>

namespace stableflow {

StillCameraCue::StillCameraCue(const StillCueSettings& settings)
    : settings_(settings),
      seen_(std::max({settings.window, settings.release_window, 1}),
            kNothingStill) {}

void StillCameraCue::reset() {
  std::fill(seen_.begin(), seen_.end(), kNothingStill);
  next_ = 0;
  frames_ = 0;
  still_ = false;
}

int StillCameraCue::frames_showing(Seen least, int frames) const {
  int count = 0;
  const size_t n = seen_.size();
  for (int i = 1; i <= frames; ++i) count += seen_[(next_ + n - i) % n] >= least;
  return count;
}

bool StillCameraCue::update(const MotionEstimate& estimate) {
  const bool group =
      estimate.still >= settings_.min_still_tracks &&
      estimate.still >= settings_.min_still_share * estimate.features;
  const bool background =
      group && estimate.still_cells >= settings_.min_background_cells;
  seen_[next_] = background ? kStillBackground
                            : group ? kStillGroup : kNothingStill;
  next_ = (next_ + 1) % seen_.size();
  frames_ = std::min<int>(frames_ + 1, static_cast<int>(seen_.size()));

  if (still_) {
    const int w = settings_.release_window;
    if (frames_ >= w &&
        frames_showing(kStillGroup, w) < settings_.release_share * w) {
      // Moving: still again only after a whole window of it.
      reset();
    }
  } else {
    const int w = settings_.window;
    still_ = frames_ >= w && frames_showing(kStillBackground, w) >=
                                 settings_.hold_share * w;
  }
  return still_;
}

}  // namespace stableflow
