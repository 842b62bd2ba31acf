#include "stabilizer.h"

#include <chrono>

#include "gaussian_window.h"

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
  return e;
}

}  // namespace

Stabilizer::Stabilizer(int width, int height,
                       const StabilizerSettings& settings,
                       std::unique_ptr<MotionEstimator> estimator)
    : width_(width),
      height_(height),
      settings_(settings),
      radius_(settings.radius()),
      weights_(gaussian_weights(radius_, settings.sigma)),
      estimator_(std::move(estimator)),
      estimator_settings_(estimator_settings_from(settings)) {
  if (!estimator_)
    estimator_ = std::make_unique<LkMotionEstimator>(estimator_settings_);
}

void Stabilizer::update_settings(const StabilizerSettings& settings) {
  const bool sigma_changed = settings.sigma != settings_.sigma;
  settings_ = settings;
  if (sigma_changed) weights_ = gaussian_weights(radius_, settings_.sigma);
  const LkEstimatorSettings e = estimator_settings_from(settings_);
  if (e.max_features != estimator_settings_.max_features ||
      e.model != estimator_settings_.model) {
    estimator_settings_ = e;
    if (auto* lk = dynamic_cast<LkMotionEstimator*>(estimator_.get()))
      lk->configure(e);
  }
}

void Stabilizer::reset() {
  estimator_->reset();
  cuts_.reset();
  clock_.reset();
  physics_ = SpringDamperPath();
  startup_steps_.clear();
  measured_path_ = Similarity();
  next_index_ = 0;
  frames_.clear();
  popped_in_history_ = 0;
  adaptive_zoom_.reset();
  radius_ = settings_.radius();
  weights_ = gaussian_weights(radius_, settings_.sigma);
}

void Stabilizer::push(const AnalysisInput& input,
                      std::optional<double> timestamp, bool discontinuous) {
  FrameResult r;
  r.index = next_index_++;

  const auto start = std::chrono::steady_clock::now();
  const double factor =
      make_analysis_image(input.plane, input.order, settings_.analysis_width,
                          resize_scratch_, gray_);
  denoise_analysis(gray_, denoised_, settings_.denoise);
  if (discontinuous) estimator_->reset();
  r.estimate = estimator_->estimate(denoised_);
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
  // A new scene owes nothing to the old one's path: the first pass starts
  // afresh from it (and the Gaussian keeps to one side of the cut).
  r.scene_cut = cuts_.update(denoised_, r.estimate.valid);
  if (r.scene_cut) {
    if (!startup_steps_.empty()) start_physics();
    physics_ = SpringDamperPath();
  }
  const auto physics_start = std::chrono::steady_clock::now();
  const double dt = clock_.step(timestamp);
  if (physics_.started()) {
    r.physics_path = physics_.advance(measured_path_, dt, settings_.spring);
    frames_.push_back(r);
  } else {
    startup_steps_.push_back(dt);
    frames_.push_back(r);
    if (startup_steps_.size() > static_cast<size_t>(radius_)) start_physics();
  }
  frames_.back().smooth_seconds = seconds_since(physics_start);
}

void Stabilizer::start_physics() {
  // The virtual camera starts at the Gaussian mean of the first frames'
  // measured paths rather than on the first frame, whose shake would
  // otherwise be held and let go only slowly.
  const size_t first = first_waiting();
  const Similarity start = gaussian_smooth_at(
      frames_.size() - first, 0, weights_,
      [this, first](size_t i) { return frames_[first + i].measured_path; });
  physics_.start(start, frames_[first].measured_path);
  frames_[first].physics_path = start;
  for (size_t i = first + 1; i < frames_.size(); ++i)
    frames_[i].physics_path = physics_.advance(
        frames_[i].measured_path, startup_steps_[i - first], settings_.spring);
  startup_steps_.clear();
}

std::optional<FrameResult> Stabilizer::pop(bool draining) {
  const size_t position = popped_in_history_;
  if (position >= frames_.size()) return std::nullopt;
  const size_t ahead = frames_.size() - 1 - position;
  if (!draining && ahead < static_cast<size_t>(radius_)) return std::nullopt;
  if (position >= first_waiting()) start_physics();  // draining a short start

  FrameResult& r = frames_[position];
  const auto start = std::chrono::steady_clock::now();
  r.smoothed_path = smooth_at(position);
  r.correction = bound_correction(r.smoothed_path - r.measured_path, limits());
  r.zoom = zoom_for(position, r.correction);
  r.smooth_seconds += seconds_since(start);
  ++popped_in_history_;
  FrameResult out = r;
  trim_history();
  return out;
}

CorrectionLimits Stabilizer::limits() const {
  return correction_limits(width_, height_, settings_.max_shift,
                           settings_.max_angle, settings_.model);
}

Similarity Stabilizer::smooth_at(size_t i) const {
  const auto [first, end] = scene_span(
      first_waiting(), i, [this](size_t j) { return frames_[j].scene_cut; });
  return gaussian_smooth_at(
      end - first, i - first, weights_,
      [this, first = first](size_t j) { return frames_[first + j].physics_path; });
}

Similarity Stabilizer::correction_at(size_t i) const {
  return bound_correction(smooth_at(i) - frames_[i].measured_path, limits());
}

double Stabilizer::zoom_for(size_t position, const Similarity& correction) {
  if (settings_.border == BorderMode::kCrop) return zoom();
  if (settings_.border != BorderMode::kZoom) return 1.0;
  // What this frame and each frame already pushed after it need, so that
  // the zoom can start rising before a large correction arrives.
  const double ceiling = crop_zoom(limits(), width_, height_);
  zoom_needs_.clear();
  zoom_needs_.push_back(needed_zoom(correction, width_, height_, ceiling));
  for (size_t i = position + 1; i < first_waiting(); ++i)
    zoom_needs_.push_back(
        needed_zoom(correction_at(i), width_, height_, ceiling));
  return adaptive_zoom_.next(zoom_needs_.data(), zoom_needs_.size());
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
      return crop_zoom(limits(), width_, height_);
    case BorderMode::kZoom:
      return adaptive_zoom_.zoom();
    default:
      return 1.0;
  }
}

}  // namespace stableflow
