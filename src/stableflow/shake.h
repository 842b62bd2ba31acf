// Known, repeatable camera shake, for tests, demos and measurements.
#pragma once

#include <cstdint>
#include <vector>

#include "types.h"

namespace stableflow {

struct ShakeSettings {
  std::uint64_t seed = 1;
  double translation = 8.0;  // RMS displacement per axis, pixels
  double rotation = 0.5;     // RMS rotation, degrees
  double low_hz = 1.0;       // band of the shake (hand shake: 1-12 Hz)
  double high_hz = 12.0;
  double jolt_rate = 0.0;       // mean jolts per second
  double jolt_amplitude = 0.0;  // peak displacement of a jolt, pixels
  // A walker's or a breathing holder's sway on top of the shake: its peak
  // displacement per axis in pixels (0 = none), band-limited like the
  // shake but slow, where most of real handheld shake is (0.5-2 Hz).
  double sway = 0.0;
  double sway_low_hz = 0.5;
  double sway_high_hz = 2.0;
};

// Band-limited pseudo-random shake: per axis a sum of sinusoids with
// log-spread frequencies in [low_hz, high_hz] and seeded random phases,
// clipped at three times its RMS so that the largest excursion is known.
// Jolts are raised-cosine pulses of 0.25 s at seeded random times.
// Depends only on the seed and the time: the same shake on any machine.
class ShakeGenerator {
 public:
  explicit ShakeGenerator(const ShakeSettings& settings);
  // The displacement of the camera at time t (seconds), about the frame
  // centre, in pixels and radians.
  Similarity at(double t) const;
  // Bounds on |dx|, |dy| and |angle| over all time.
  double max_translation() const;
  double max_angle() const;

 private:
  struct Tone {
    double hz, phase, amplitude;
  };
  double axis(const std::vector<Tone>& tones, double rms, double t) const;
  Similarity jolt(double t) const;

  ShakeSettings settings_;
  std::vector<Tone> x_, y_, angle_;
  std::vector<Tone> sway_x_, sway_y_;
};

// A small portable PRNG (splitmix64): the same numbers on every platform,
// unlike the distributions of <random>.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }

 private:
  std::uint64_t state_;
};

}  // namespace stableflow
