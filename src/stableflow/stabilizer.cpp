#include "stabilizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "fixed_camera_estimator.h"
#include "gaussian_window.h"
#include "warper.h"

namespace stableflow {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

LkEstimatorSettings estimator_settings_from(const StabilizerSettings& s) {
  LkEstimatorSettings e;
  e.max_features = s.max_features;
  e.model = s.model;
  e.fixed_camera = s.tripod;
  return e;
}

// A fixed camera is measured against its background, any other frame to
// frame.
std::unique_ptr<MotionEstimator> estimator_for(const LkEstimatorSettings& e) {
  if (e.fixed_camera) return std::make_unique<FixedCameraEstimator>(e);
  return std::make_unique<LkMotionEstimator>(e);
}

// The same settings for the fixed camera's estimator (auto_tripod's).
LkEstimatorSettings fixed_camera_settings(LkEstimatorSettings e) {
  e.fixed_camera = true;
  return e;
}

}  // namespace

SpringSettings tripod_spring() {
  SpringSettings s;
  s.k = s.k_rotation = 0.25;
  s.anchor = DamperAnchor::kRest;
  s.k_follow = 0.0;
  return s;
}

Stabilizer::Stabilizer(int width, int height,
                       const StabilizerSettings& settings,
                       std::unique_ptr<MotionEstimator> estimator)
    : width_(width),
      height_(height),
      settings_(settings),
      radius_(settings.radius()),
      weights_(gaussian_weights(radius_, settings.sigma)),
      estimator_(std::move(estimator)),
      estimator_settings_(estimator_settings_from(settings)),
      planner_(width, height) {
  plan_window_.reserve(radius_ + 1 + kMaxPredictedFrames);
  if (!estimator_) {
    estimator_ = estimator_for(estimator_settings_);
    own_estimator_ = true;
  }
}

void Stabilizer::update_settings(const StabilizerSettings& settings) {
  const bool sigma_changed = settings.sigma != settings_.sigma;
  settings_ = settings;
  if (sigma_changed) weights_ = gaussian_weights(radius_, settings_.sigma);
  const LkEstimatorSettings e = estimator_settings_from(settings_);
  if (e.max_features != estimator_settings_.max_features ||
      e.model != estimator_settings_.model ||
      e.fixed_camera != estimator_settings_.fixed_camera) {
    const bool kind_changed =
        e.fixed_camera != estimator_settings_.fixed_camera;
    estimator_settings_ = e;
    if (own_estimator_ && kind_changed) {
      // The other kind starts afresh: its first frame's motion is unknown,
      // and the path holds over it.
      estimator_ = estimator_for(e);
    } else if (auto* lk = dynamic_cast<LkMotionEstimator*>(estimator_.get())) {
      lk->configure(e);
    } else if (auto* fixed = dynamic_cast<FixedCameraEstimator*>(estimator_.get())) {
      fixed->configure(e);
    }
    if (still_estimator_)
      static_cast<FixedCameraEstimator&>(*still_estimator_)
          .configure(fixed_camera_settings(e));
  }
  if (held_still_ && !follows_still_cue()) {
    // The cue no longer decides: the estimator asked for resumes, from
    // scratch (its first frame's motion is unknown, the path holds).
    held_still_ = false;
    estimator_->reset();
  }
  if (!follows_still_cue()) still_cue_.reset();
}

void Stabilizer::restart_still_cue(const cv::Mat& gray) {
  still_cue_.reset();
  if (!held_still_) return;
  held_still_ = false;
  estimator_->reset();
  estimator_->estimate(gray);
}

void Stabilizer::follow_still_cue(const MotionEstimate& estimate,
                                  const cv::Mat& gray) {
  if (still_cue_.update(estimate) == held_still_) return;
  held_still_ = still_cue_.still();
  if (held_still_ && !still_estimator_)
    still_estimator_ = estimator_for(fixed_camera_settings(estimator_settings_));
  // The estimator taking over starts from this image: the next frame's
  // motion is measured from it, and the still one's background is as the
  // camera shows it now.
  MotionEstimator& next = active_estimator();
  next.reset();
  next.estimate(gray);
}

void Stabilizer::reset() {
  estimator_->reset();
  if (still_estimator_) still_estimator_->reset();
  still_cue_.reset();
  held_still_ = false;
  cuts_.reset();
  clock_.reset();
  camera_ = VirtualCamera();
  measured_path_ = Similarity();
  next_index_ = 0;
  frames_.clear();
  popped_in_history_ = 0;
  adaptive_zoom_.reset();
  held_zoom_.reset();
  plan_zoom_ = 1.0;
  planner_.reset();
  plan_past_.clear();
  radius_ = settings_.radius();
  weights_ = gaussian_weights(radius_, settings_.sigma);
  plan_window_.reserve(radius_ + 1 + kMaxPredictedFrames);
}

void Stabilizer::push(const AnalysisInput& input,
                      std::optional<double> timestamp, bool discontinuous) {
  FrameResult r;
  r.index = next_index_++;
  r.discontinuous = discontinuous;

  const auto start = std::chrono::steady_clock::now();
  const double factor =
      make_analysis_image(input.plane, input.order, settings_.analysis_width,
                          analysis_scratch_, gray_);
  denoise_analysis(gray_, denoised_, settings_.denoise);
  if (discontinuous) {
    estimator_->reset();
    if (still_estimator_) still_estimator_->reset();
  }
  r.held_still = held_still_;
  r.estimate = active_estimator().estimate(denoised_);
  if (follows_still_cue()) follow_still_cue(r.estimate, denoised_);
  r.estimate_seconds = seconds_since(start);
  if (r.estimate.valid) {
    r.estimate.motion.dx *= factor;
    r.estimate.motion.dy *= factor;
  } else {
    // Motion unknown: hold the path rather than guess (a jump in the path
    // would become a jump in the output).
    r.estimate.motion = Similarity();
  }

  measured_path_ = measured_path_ + r.estimate.motion;
  r.measured_path = measured_path_;
  // A new scene owes nothing to the old one's path: pop() starts the first
  // pass afresh there and keeps the Gaussian to one side of the cut.
  // A cut is a picture whose tracks are lost, not one whose motion is
  // unknown (the fixed camera's pose holds while an object hides the
  // background).
  r.scene_cut =
      cuts_.update(denoised_, r.estimate.valid || r.estimate.tracked);
  // A new scene may be another camera: the cue learns it afresh.
  if (r.scene_cut && follows_still_cue()) restart_still_cue(denoised_);
  r.step_seconds = clock_.step(timestamp);
  frames_.push_back(r);
}

std::optional<FrameResult> Stabilizer::pop(bool draining) {
  const size_t position = popped_in_history_;
  if (position >= frames_.size()) return std::nullopt;
  const size_t ahead = frames_.size() - 1 - position;
  if (!draining && ahead < static_cast<size_t>(radius_)) return std::nullopt;

  FrameResult& r = frames_[position];
  const auto start = std::chrono::steady_clock::now();
  // The tripod mode is the physics' (one soft spring to rest): it holds
  // over the plan too.  Each smoother starts afresh when the other ran
  // the frame before, from where the output was.
  if (plans()) {
    camera_ = VirtualCamera();
    plan_frame(position, draining);
  } else {
    planner_.reset();
    plan_past_.clear();
    r.smoothed_path = smooth_at(position);
    r.physics_path = first_pass(camera_, position, r.smoothed_path);
    r.correction = bound_correction(r.physics_path - r.measured_path, limits());
    r.zoom = zoom_for(position, r.correction);
  }
  const cv::Size size(width_, height_);
  r.uncovered = uncovered_share(
      plane_warp_matrix(r.correction, r.zoom, size, size), size);
  r.smooth_seconds = seconds_since(start);
  ++popped_in_history_;
  FrameResult out = r;
  trim_history();
  return out;
}

std::pair<size_t, size_t> Stabilizer::scene_of(size_t i) const {
  return scene_span(frames_.size(), i,
                    [this](size_t j) { return frames_[j].scene_cut; });
}

Similarity Stabilizer::smooth_at(size_t i) const {
  const auto [first, end] = scene_of(i);
  return gaussian_smooth_at(
      end - first, i - first, weights_,
      [this, first = first](size_t j) { return frames_[first + j].measured_path; });
}

Similarity Stabilizer::lead_at(size_t i, size_t scene_end) const {
  const size_t j = std::min(i + static_cast<size_t>(radius_), scene_end - 1);
  return frames_[j].measured_path;
}

Similarity Stabilizer::first_pass(VirtualCamera& camera, size_t i,
                                  const Similarity& target) const {
  // The spring pulls towards the Gaussian of the path and its guide follows
  // the path a half window ahead: the frames the Gaussian waits for anyway
  // let the guide see a pan coming instead of learning of it late.  A
  // stream or a scene starts at rest on its Gaussian (the mean of its first
  // frames), not on its first frame's shake.
  const size_t scene_end = scene_of(i).second;
  const Similarity lead = lead_at(i, scene_end);
  if (!camera.started() || frames_[i].scene_cut) {
    camera.start(target, target, lead);
    return target;
  }
  // Where the Gaussian's window is cut short (the end of the stream, the
  // frames before a cut, the provisional frames the zoom looks at) its
  // path keeps more of the shake, which the follower would take for a
  // motion: those frames keep the follower's share where it was.
  const bool window_cut = scene_end - 1 - i < static_cast<size_t>(radius_);
  // Without a window there is nothing ahead to tell a pan from shake by,
  // and the follower only adds its own shake: off.
  SpringSettings spring = settings_.tripod ? tripod_spring() : settings_.spring;
  if (radius_ == 0) spring.k_follow = 0.0;
  return camera.advance(target, lead, frames_[i].measured_path,
                        frames_[i].step_seconds, spring, window_cut);
}

PlannerSettings Stabilizer::planner_settings(double measured_rate_hz) const {
  PlannerSettings p;
  p.crop = settings_.crop;
  p.cutoff_hz = settings_.cutoff_hz;
  p.max_angle = limits().angle;
  // Only a border that fills what the corners uncover can allow them out.
  p.fill_allowance =
      settings_.border == BorderMode::kFill ? settings_.fill_allowance : 0.0;
  // Live with kFill the zoom is not planned but held (see plan_frame).
  p.plan_zoom = settings_.border == BorderMode::kZoom ||
                (settings_.border == BorderMode::kFill &&
                 predicted_frames(measured_rate_hz) == 0);
  return p;
}

namespace {

bool all_finite(const std::vector<Similarity>& path) {
  for (const Similarity& f : path)
    if (!std::isfinite(f.dx) || !std::isfinite(f.dy) ||
        !std::isfinite(f.angle) || !std::isfinite(f.log_scale))
      return false;
  return true;
}

}  // namespace

void Stabilizer::plan_frame(size_t position, bool draining) {
  FrameResult& r = frames_[position];
  const size_t scene_end = scene_of(position).second;
  if (r.scene_cut) {
    // A new scene: nothing shown before it says where its path should go.
    planner_.reset();
    plan_past_.clear();
  }
  plan_window_.clear();
  double seconds = 0.0;
  for (size_t i = position; i < scene_end; ++i) {
    plan_window_.push_back(frames_[i].measured_path);
    seconds += frames_[i].step_seconds;
  }
  const double rate = plan_window_.size() / std::max(seconds, 1e-6);
  const size_t held = plan_window_.size();
  // Beyond the newest frame (not at the end of the stream or of the scene,
  // where the path ends), the camera stays where that frame has it.
  if (!draining && scene_end == frames_.size()) {
    const Similarity newest = plan_window_.back();
    plan_window_.resize(held + predicted_frames(rate), newest);
  }
  const PlannerSettings p = planner_settings(rate);
  const std::vector<Similarity>& plan =
      planner_.plan(plan_window_, plan_past_, rate, p);
  if (!all_finite(plan)) {
    // A path gone wrong (never seen; a guard): no correction, and the next
    // frame plans afresh.
    planner_.reset();
    plan_past_.clear();
    r.smoothed_path = r.physics_path = r.measured_path;
    r.correction = Similarity();
    r.zoom = zoom();
    return;
  }
  r.smoothed_path = r.physics_path = plan[0];
  r.correction = plan[0] - r.measured_path;
  plan_past_.push_back(plan[0]);
  if (plan_past_.size() > 2) plan_past_.erase(plan_past_.begin());

  if (settings_.border == BorderMode::kCrop) {
    r.zoom = zoom();
  } else if (p.plan_zoom) {
    // The plan's own window.
    r.zoom = std::min(1.0 / planner_.kept()[0], plan_zoom_ceiling(rate));
    plan_zoom_ = r.zoom;
  } else if (settings_.border == BorderMode::kFill) {
    // Live: the zoom rises as the corrections first need it, up to
    // kPredictedFillZoomCeiling, and stays: a zoom planned over a quarter
    // second breathes with the shake (docs/algorithm.md).  A stream that
    // needs a zoom from its first frames starts there rather than zooming
    // in while it plays.  What a larger correction uncovers is filled.
    corrections_.clear();
    for (size_t j = 0; j < held; ++j)
      corrections_.push_back(plan[j] - plan_window_[j]);
    const double ceiling = plan_zoom_ceiling(rate);
    if (plan_past_.size() == 1) {
      for (const Similarity& c : corrections_)
        if (needed_zoom(c, width_, height_, ceiling) > 1.0 + 1e-6)
          held_zoom_.start_at(ceiling);
    }
    r.zoom = plan_zoom_ = scheduled_zoom(held_zoom_, corrections_, ceiling);
  } else {
    r.zoom = 1.0;
  }
}

size_t Stabilizer::predicted_frames(double measured_rate_hz) const {
  // The nominal rate (the caps') where there is one, not the timestamps':
  // a burst of frames stamped microseconds apart must not make the window
  // huge, nor a gap make it short.  Without one, the timestamps', bounded.
  const std::optional<double> step = clock_.nominal_step();
  const double rate = step && *step > 0.0 ? 1.0 / *step : measured_rate_hz;
  const double missing =
      settings_.plan_horizon * std::clamp(rate, 1.0, 240.0) - radius_;
  // ceil, not round: 1.25 s at 30 fps is 37.5 frames, and rounding would
  // hang on the last digit of the timestamps.
  if (missing <= 1e-6) return 0;
  return std::min(static_cast<size_t>(std::ceil(missing - 1e-6)),
                  kMaxPredictedFrames);
}

double Stabilizer::plan_zoom_ceiling(double measured_rate_hz) const {
  const double ceiling = PathPlanner::crop_zoom(settings_.crop);
  const bool predicts = predicted_frames(measured_rate_hz) > 0;
  if (settings_.border == BorderMode::kFill && predicts)
    return std::min(ceiling, kPredictedFillZoomCeiling);
  return ceiling;
}

double Stabilizer::scheduled_zoom(AdaptiveZoom& zoom,
                                  const std::vector<Similarity>& corrections,
                                  double ceiling) {
  zoom_needs_.clear();
  for (const Similarity& c : corrections)
    zoom_needs_.push_back(needed_zoom(c, width_, height_, ceiling));
  return zoom.next(zoom_needs_.data(), zoom_needs_.size());
}

CorrectionLimits Stabilizer::limits() const {
  const double max_angle =
      settings_.max_angle < 0.0 && plans() ? kPlanMaxAngle : settings_.max_angle;
  return correction_limits(width_, height_, settings_.max_shift, max_angle,
                           settings_.model);
}

double Stabilizer::zoom_for(size_t position, const Similarity& correction) {
  if (settings_.border == BorderMode::kCrop) return zoom();
  const bool fill = settings_.border == BorderMode::kFill;
  if (settings_.border != BorderMode::kZoom && !fill) return 1.0;
  // What this frame and each frame already pushed after it need, so that
  // the zoom can start rising before a large correction arrives.
  const CorrectionLimits bounds = limits();
  double ceiling = crop_zoom(bounds, width_, height_);
  if (fill) ceiling = std::min(ceiling, kFillZoomCeiling);
  corrections_.clear();
  corrections_.push_back(correction);
  // The frames ahead, from a copy of the spring run on as far as the
  // frames pushed go: provisional, their windows are not full yet.
  VirtualCamera camera = camera_;
  for (size_t i = position + 1; i < frames_.size(); ++i)
    corrections_.push_back(bound_correction(
        first_pass(camera, i, smooth_at(i)) - frames_[i].measured_path,
        bounds));
  return scheduled_zoom(adaptive_zoom_, corrections_, ceiling);
}

void Stabilizer::trim_history() {
  while (popped_in_history_ > static_cast<size_t>(radius_)) {
    frames_.pop_front();
    --popped_in_history_;
  }
}

double Stabilizer::zoom() const {
  switch (settings_.border) {
    case BorderMode::kCrop:
      return plans() ? PathPlanner::crop_zoom(settings_.crop)
                 : crop_zoom(limits(), width_, height_);
    case BorderMode::kZoom:
    case BorderMode::kFill:
      return plans() ? plan_zoom_ : adaptive_zoom_.zoom();
    default:
      return 1.0;
  }
}

}  // namespace stableflow
