// The stabilizer: estimation, both smoothing passes and the border policy,
// composed behind a push/pop interface that fits a streaming element.
#pragma once

#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "border.h"
#include "denoise.h"
#include "frame_clock.h"
#include "motion_estimator.h"
#include "path_planner.h"
#include "scene_cut.h"
#include "spring_damper.h"
#include "still_camera_cue.h"
#include "types.h"
#include "virtual_camera.h"

namespace stableflow {

// What turns the measured path into the output's path.
enum class Smoother {
  // The thesis' method: the Gaussian, then the spring-damper virtual camera
  // and its follower; the correction bounded by max_shift and max_angle.
  kPhysics,
  // The path planner (path_planner.h): the smoothest path over the frames
  // ahead whose crop window, `crop` of the frame smaller, stays inside
  // every frame.
  kPlan,
};

struct StabilizerSettings {
  Smoother smoother = Smoother::kPhysics;
  // kPlan: the most of the width and height that may be given up, and
  // the slowest motion removed (slower motion is taken as intended).
  // With kZoom and kFill on a file the window's size is planned, and a
  // frame gives up only what its stretch of shake needs: at 0.25 the real
  // clips keep 0.85 of the frame on average (docs/benchmarks.md, "The
  // whole picture").  Live with kFill the zoom is fixed at
  // kPredictedFillZoomCeiling and the window's rest is filled.
  double crop = 0.25;
  double cutoff_hz = 0.25;
  // kPlan: the least time ahead, in seconds, the plan spans.  Where the
  // frames held cover less (a live look-ahead), the camera is taken to stay
  // where the newest frame has it for the rest: real handheld shake is
  // mostly sway at 0.5-2 Hz around a fixed aim, and a plan that ends at the
  // newest frame takes each sway for the start of a turn (docs/algorithm.md,
  // "The plan at a live look-ahead").  The window's crop then bounds only
  // the frames held, so with BorderMode::kFill the zoom stops at
  // kPredictedFillZoomCeiling and a larger correction is filled.
  double plan_horizon = 1.25;
  // kPlan with kFill: how far (a share of the width) the crop window's
  // corners may leave the frame where the plan finds it worth it, filled
  // from earlier frames (PlannerSettings::fill_allowance).  0: never.  At
  // 0.02 the real clips' picture share falls from 0.25 to 0.19 (median),
  // each clip filling less than vid.stab's default does, on average and on
  // its worst frame (docs/benchmarks.md).
  double fill_allowance = 0.02;
  SpringSettings spring;
  // Frames in the Gaussian pass (odd; 1 = off).  Output waits for the
  // (window - 1) / 2 frames after it: with kPlan, they are what it plans over.
  int window = 15;
  double sigma = 6.0;        // its standard deviation, frames
  BorderMode border = BorderMode::kFill;
  double max_shift = 0.05;   // < 1: fraction of the frame; >= 1: pixels
  // Degrees; below 0, each smoother's own: kPhysicsMaxAngle for the
  // physics, and for the plan no cap but its crop window, which on the real
  // clips wants up to 8 degrees of turn at crop 0.2 (docs/benchmarks.md).
  double max_angle = -1.0;
  int analysis_width = 480;  // pixels; 0 = full width
  int max_features = 200;
  MotionModel model = MotionModel::kRigid;
  Denoiser denoise = Denoiser::kNone;  // on the analysis image only
  // A fixed camera (a mast, a tripod): the output holds its view instead of
  // following the camera, whatever the frequency of the motion; `spring`
  // is not used (see tripod_spring()).
  bool tripod = false;
  // Without `tripod`: a camera found still (still_camera_cue.h: most of the
  // last 15 frames show corners that did not move over a third of the
  // picture) is measured
  // against its background as in the tripod mode, until it moves again, so
  // that a bus passing a fixed camera is not followed.  The smoother stays
  // the one asked for.  Off, every frame is measured frame to frame.
  bool auto_tripod = true;

  int radius() const { return window > 1 ? (window - 1) / 2 : 0; }
};

// The plan's cap on the turn when max_angle is left to the smoother: none
// but what the crop window allows (the physics' is kPhysicsMaxAngle).
constexpr double kPlanMaxAngle = 45.0;  // degrees

// A plane to estimate motion on: the luma plane of a YUV frame, the gray
// frame, or a packed RGB frame.  Not owned; only read during push().
struct AnalysisInput {
  cv::Mat plane;
  PixelOrder order = PixelOrder::kGray;
};

// The first pass of the tripod mode: a spring whose damper resists any
// motion (kRest), so soft that only a lasting change of aim is followed
// (critically damped at 0.5 rad/s: within about 10 s), with no follower.
// Shake and sway at 0.2 Hz and above are held: a spring at k passes about
// k / (2 pi f)^2 of motion at f Hz.
SpringSettings tripod_spring();

class Stabilizer {
 public:
  Stabilizer(int width, int height, const StabilizerSettings& settings,
             std::unique_ptr<MotionEstimator> estimator = nullptr);

  // Settings may change between frames; the window only through reset().
  void update_settings(const StabilizerSettings& settings);
  const StabilizerSettings& settings() const { return settings_; }

  void set_nominal_frame_duration(std::optional<double> seconds) {
    clock_.set_nominal_step(seconds);
  }

  // Adds the next frame.  `timestamp` in seconds, if known.  A frame that
  // starts a new scene (see scene_cut.h) restarts the path.  `discontinuous`
  // says that this frame does not follow the previous one (a seek, lost
  // frames): its motion is taken as unknown and the path held.
  void push(const AnalysisInput& input, std::optional<double> timestamp,
            bool discontinuous = false);

  // The result for the oldest frame not yet popped, once the window ahead of
  // it is full, or at once when draining (end of stream).
  std::optional<FrameResult> pop(bool draining = false);

  size_t pending() const { return frames_.size() - popped_in_history_; }
  int delay_frames() const { return settings_.radius(); }

  // Forgets every frame and the path: the next frame starts afresh.
  void reset();

  double zoom() const;
  // kPlan: the frames the last plan spanned, those held and those beyond
  // (see plan_horizon).
  size_t plan_span() const { return plan_window_.size(); }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void trim_history();
  // The estimator that measures the next frame.
  MotionEstimator& active_estimator() {
    return held_still_ ? *still_estimator_ : *estimator_;
  }
  // auto_tripod: whether the cue may switch estimators (the stabilizer's
  // own, not one the tripod mode or the constructor fixed).
  bool follows_still_cue() const {
    return settings_.auto_tripod && !settings_.tripod && own_estimator_;
  }
  // Feeds the cue this frame's estimate; where it changes its mind, the
  // other estimator starts from this frame, so no frame's motion is lost.
  void follow_still_cue(const MotionEstimate& estimate, const cv::Mat& gray);
  // At a scene cut: the cue forgets, and the frame-to-frame estimator
  // measures from this image on.
  void restart_still_cue(const cv::Mat& gray);
  // The Gaussian pass at frames_[i]: the measured path averaged over the
  // frames of its own scene in the window.
  Similarity smooth_at(size_t i) const;
  // The frames [first, end) of frames_[i]'s scene in the window.
  std::pair<size_t, size_t> scene_of(size_t i) const;
  // What the spring's guide follows at frames_[i]: the measured path a
  // half window later (as far as the frames pushed and the scene, which
  // ends at `scene_end`, go).
  Similarity lead_at(size_t i, size_t scene_end) const;
  // Advances `camera` to frames_[i], pulled towards `target` (the
  // Gaussian there), restarting it at a cut; returns the virtual camera.
  Similarity first_pass(VirtualCamera& camera, size_t i,
                        const Similarity& target) const;
  // kPlan: plans frames_[position] and the frames after it in its scene,
  // sets its paths and correction, and leaves the plan in plan_.
  void plan_frame(size_t position, bool draining);
  // The plan runs the frame: asked for, and not overruled by the tripod
  // mode, which is the physics' (one soft spring to rest).
  bool plans() const {
    return settings_.smoother == Smoother::kPlan && !settings_.tripod;
  }
  PlannerSettings planner_settings(double measured_rate_hz) const;
  // kPlan: how many frames beyond those held the plan takes the camera to
  // stay still for (see plan_horizon), at the nominal frame rate, or at
  // `measured_rate_hz` (the timestamps') without one.
  size_t predicted_frames(double measured_rate_hz) const;
  double plan_zoom_ceiling(double measured_rate_hz) const;
  static constexpr size_t kMaxPredictedFrames = 300;  // 1.25 s at 240 fps
  // The zoom of the frame at `position` given each frame's correction from
  // there on as far as is known (needs[0] is that frame's).
  double scheduled_zoom(AdaptiveZoom& zoom,
                        const std::vector<Similarity>& corrections,
                        double ceiling);
  double zoom_for(size_t position, const Similarity& correction);
  CorrectionLimits limits() const;

  int width_, height_;
  StabilizerSettings settings_;
  int radius_;  // fixed between resets
  std::vector<double> weights_;
  std::unique_ptr<MotionEstimator> estimator_;
  // Whether estimator_ is the stabilizer's own (made from the settings) or
  // one given to the constructor, which the settings do not replace.
  bool own_estimator_ = false;
  LkEstimatorSettings estimator_settings_;
  // auto_tripod: the fixed camera's estimator, made when the cue first
  // finds the camera still, and measuring while it stays still (held_still_).
  std::unique_ptr<MotionEstimator> still_estimator_;
  StillCameraCue still_cue_;
  bool held_still_ = false;
  FrameClock clock_;
  VirtualCamera camera_;
  SceneCutDetector cuts_;
  Similarity measured_path_;
  std::uint64_t next_index_ = 0;
  // Frames still in the window: up to radius_ already popped (the past half
  // of the next frame's window), then the ones not yet popped.
  std::deque<FrameResult> frames_;
  size_t popped_in_history_ = 0;
  PathPlanner planner_;
  std::vector<Similarity> plan_window_, plan_past_, corrections_;
  AdaptiveZoom adaptive_zoom_;
  double plan_zoom_ = 1.0;  // the plan's zoom of the last frame shown
  // Live with kFill: a zoom that rises to what the corrections need and
  // never relaxes.
  AdaptiveZoom held_zoom_{std::numeric_limits<double>::infinity()};
  std::vector<double> zoom_needs_;
  AnalysisScratch analysis_scratch_;
  cv::Mat gray_, denoised_;
};

}  // namespace stableflow
