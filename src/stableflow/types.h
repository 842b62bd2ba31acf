// Plain value types shared by every stage of the stabilizer core.
#pragma once

#include <cstdint>

namespace stableflow {

// A similarity transform about the frame centre, in full-resolution pixels
// and radians.  It is used for three things: the motion between two frames,
// a point on a camera path (the sum of motions), and a correction.  Keeping
// the four parameters separate (instead of a 2x3 matrix) lets each axis be
// smoothed on its own and keeps every figure readable in logs and CSV rows.
struct Similarity {
  double dx = 0.0;         // horizontal translation, pixels (right is +)
  double dy = 0.0;         // vertical translation, pixels (down is +)
  double angle = 0.0;      // rotation, radians (clockwise on screen is +)
  double log_scale = 0.0;  // natural log of the zoom factor

  Similarity operator+(const Similarity& o) const {
    return {dx + o.dx, dy + o.dy, angle + o.angle, log_scale + o.log_scale};
  }
  Similarity operator-(const Similarity& o) const {
    return {dx - o.dx, dy - o.dy, angle - o.angle, log_scale - o.log_scale};
  }
  Similarity operator*(double f) const {
    return {dx * f, dy * f, angle * f, log_scale * f};
  }
};

enum class MotionModel {
  kTranslation,  // dx, dy
  kRigid,        // dx, dy, angle (the thesis' model)
  kSimilarity,   // dx, dy, angle, scale
};

enum class BorderMode {
  kBlack,      // uncovered pixels are black
  kReplicate,  // uncovered pixels repeat the nearest edge pixel
  kCrop,       // a fixed zoom large enough that no border can appear
  kZoom,       // a zoom that grows only as much as each correction needs
  kFill,       // kZoom up to kFillZoomCeiling; beyond, uncovered pixels keep
               // what the previous output frame showed there
};

// The largest zoom of BorderMode::kFill: 93% of the frame's width and
// height stay in view.
constexpr double kFillZoomCeiling = 1.075;

// The largest zoom of BorderMode::kFill under a plan that looks beyond the
// frames it holds (a live look-ahead, see StabilizerSettings::plan_horizon):
// 90% of the width and height stay in view, as phones' preview
// stabilization allows.
constexpr double kPredictedFillZoomCeiling = 1.0 / 0.9;

// What the motion estimator found between the previous frame and this one.
struct MotionEstimate {
  Similarity motion;     // maps previous-frame points to this frame's points
  int features = 0;      // corners tracked (after the forward-backward check)
  int inliers = 0;       // RANSAC inliers: the confidence of the estimate
  int still = 0;         // tracks that moved under kStillTrackMotion
                         // (motion_estimator.h) since the previous image
  int still_cells = 0;   // of the 12 cells of a 4 x 3 grid over the
                         // previous image, those holding a still track
  bool valid = false;    // false: too few inliers, motion unknown
  // The previous picture's tracks went on into this one, whether or not
  // they told the motion (a fixed camera's pose may hold while an object
  // hides its background): false, and the picture may be a new scene.
  bool tracked = false;
};

// Everything the stabilizer decided about one frame, for the warp and for
// applications that want per-frame figures.
struct FrameResult {
  std::uint64_t index = 0;   // 0-based frame number since the last reset
  MotionEstimate estimate;   // motion from the previous frame to this one
  Similarity measured_path;  // accumulated measured motion
  Similarity smoothed_path;  // the Gaussian of the measured path
  Similarity physics_path;   // the spring-damper virtual camera over it:
                             // the final path
  Similarity correction;     // applied to the frame (bounded)
  double zoom = 1.0;         // extra zoom applied by the border policy
  double uncovered = 0.0;    // share of the output the warp leaves with no
                             // input pixel (black, replicated or filled)
  double step_seconds = 0.0;  // time since the previous frame (frame clock)
  bool scene_cut = false;    // a new scene starts here: the path restarts
  bool discontinuous = false;  // pushed as not following the frame before
  // The camera was found still (StabilizerSettings::auto_tripod) and this
  // frame measured against its background, as with the tripod mode.
  bool held_still = false;
  double estimate_seconds = 0.0;  // wall time spent estimating this frame
  double smooth_seconds = 0.0;    // wall time of both smoothing passes
};

}  // namespace stableflow
