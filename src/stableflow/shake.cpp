#include "shake.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTones = 32;
constexpr double kClip = 3.0;  // times the RMS
constexpr double kJoltSeconds = 0.25;
constexpr int kSwayTones = 8;
// The sway's tones come from a stream of their own, so that adding sway
// leaves a seed's shake as it was.
constexpr std::uint64_t kSwayStream = 0x5A5A17C3E1F00D11ull;

}  // namespace

std::uint64_t SplitMix64::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

ShakeGenerator::ShakeGenerator(const ShakeSettings& settings)
    : settings_(settings) {
  SplitMix64 rng(settings.seed);
  const double lo = std::max(1e-3, std::min(settings.low_hz, settings.high_hz));
  const double hi = std::max(lo, std::max(settings.low_hz, settings.high_hz));
  // Equal amplitudes: the RMS of a sum of N unit sines is sqrt(N / 2).
  const double amplitude = 1.0 / std::sqrt(kTones / 2.0);
  for (auto* tones : {&x_, &y_, &angle_}) {
    for (int i = 0; i < kTones; ++i) {
      const double u = (i + rng.uniform()) / kTones;  // stratified in log f
      tones->push_back({lo * std::pow(hi / lo, u), 2 * kPi * rng.uniform(),
                        amplitude});
    }
  }
  if (settings.sway == 0.0) return;
  SplitMix64 sway_rng(settings.seed ^ kSwayStream);
  const double sway_lo = std::max(1e-3, settings.sway_low_hz);
  const double sway_hi = std::max(sway_lo, settings.sway_high_hz);
  const double sway_amplitude = 1.0 / std::sqrt(kSwayTones / 2.0);
  for (auto* tones : {&sway_x_, &sway_y_}) {
    for (int i = 0; i < kSwayTones; ++i) {
      const double u = (i + sway_rng.uniform()) / kSwayTones;
      tones->push_back({sway_lo * std::pow(sway_hi / sway_lo, u),
                        2 * kPi * sway_rng.uniform(), sway_amplitude});
    }
  }
}

double ShakeGenerator::axis(const std::vector<Tone>& tones, double rms,
                            double t) const {
  double v = 0.0;
  for (const Tone& tone : tones)
    v += tone.amplitude * std::sin(2 * kPi * tone.hz * t + tone.phase);
  return rms * std::clamp(v, -kClip, kClip);
}

Similarity ShakeGenerator::jolt(double t) const {
  Similarity j;
  if (settings_.jolt_rate <= 0.0 || settings_.jolt_amplitude == 0.0) return j;
  // One slot a second may hold a jolt; the slot's own seed decides whether,
  // when and which way, so that any time can be evaluated without state.
  const long slot_now = static_cast<long>(std::floor(t));
  for (long slot = slot_now - 1; slot <= slot_now; ++slot) {
    SplitMix64 rng(settings_.seed ^ (0xD1B54A32D192ED03ull *
                                     static_cast<std::uint64_t>(slot + 1000003)));
    if (rng.uniform() >= std::min(1.0, settings_.jolt_rate)) continue;
    const double start = slot + rng.uniform();
    const double direction = 2 * kPi * rng.uniform();
    const double u = (t - start) / kJoltSeconds;
    if (u < 0.0 || u > 1.0) continue;
    const double pulse = 0.5 - 0.5 * std::cos(2 * kPi * u);
    j.dx += settings_.jolt_amplitude * pulse * std::cos(direction);
    j.dy += settings_.jolt_amplitude * pulse * std::sin(direction);
  }
  return j;
}

Similarity ShakeGenerator::at(double t) const {
  Similarity s;
  s.dx = axis(x_, settings_.translation, t);
  s.dy = axis(y_, settings_.translation, t);
  s.angle = axis(angle_, settings_.rotation * kPi / 180.0, t);
  if (!sway_x_.empty()) {
    // Clipped at three times its RMS, like the shake: `sway` is its peak.
    s.dx += axis(sway_x_, settings_.sway / kClip, t);
    s.dy += axis(sway_y_, settings_.sway / kClip, t);
  }
  return s + jolt(t);
}

double ShakeGenerator::max_translation() const {
  // Two jolts can overlap only when slots are adjacent: at most twice.
  const double jolts = settings_.jolt_rate > 0.0
                           ? 2.0 * std::fabs(settings_.jolt_amplitude)
                           : 0.0;
  return kClip * settings_.translation + std::fabs(settings_.sway) + jolts;
}

double ShakeGenerator::max_angle() const {
  return kClip * (settings_.rotation * kPi / 180.0);
}

}  // namespace stableflow
