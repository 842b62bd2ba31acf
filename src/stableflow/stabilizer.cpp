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
  measured_path_ = Similarity();
  next_index_ = 0;
  frames_.clear();
  popped_in_history_ = 0;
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
  // A new scene owes nothing to the old one's path: start the first pass
  // afresh here (pop() keeps the Gaussian on one side of the cut too).
  r.scene_cut = cuts_.update(denoised_, r.estimate.valid);
  if (r.scene_cut) physics_.reset(measured_path_);
  const auto physics_start = std::chrono::steady_clock::now();
  const double dt = clock_.step(timestamp);
  r.physics_path = physics_.advance(measured_path_, dt, settings_.spring);
  r.smooth_seconds = seconds_since(physics_start);
  frames_.push_back(r);
}

std::optional<FrameResult> Stabilizer::pop(bool draining) {
  const size_t position = popped_in_history_;
  if (position >= frames_.size()) return std::nullopt;
  const size_t ahead = frames_.size() - 1 - position;
  if (!draining && ahead < static_cast<size_t>(radius_)) return std::nullopt;

  FrameResult& r = frames_[position];
  const auto start = std::chrono::steady_clock::now();
  const auto [first, end] = scene_span(
      frames_.size(), position, [this](size_t i) { return frames_[i].scene_cut; });
  r.smoothed_path = gaussian_smooth_at(
      end - first, position - first, weights_,
      [this, first = first](size_t i) { return frames_[first + i].physics_path; });
  const CorrectionLimits limits =
      correction_limits(width_, height_, settings_.max_shift,
                        settings_.max_angle, settings_.model);
  r.correction = bound_correction(r.smoothed_path - r.measured_path, limits);
  r.zoom = zoom();
  r.smooth_seconds += seconds_since(start);
  ++popped_in_history_;
  FrameResult out = r;
  trim_history();
  return out;
}

void Stabilizer::trim_history() {
  while (popped_in_history_ > static_cast<size_t>(radius_)) {
    frames_.pop_front();
    --popped_in_history_;
  }
}

double Stabilizer::zoom() const {
  if (settings_.border != BorderMode::kCrop) return 1.0;
  return crop_zoom(correction_limits(width_, height_, settings_.max_shift,
                                     settings_.max_angle, settings_.model),
                   width_, height_);
}

}  // namespace stableflow
