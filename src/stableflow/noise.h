// Image noise of the three kinds the thesis studies, seeded and repeatable.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

namespace stableflow {

struct NoiseSettings {
  double awgn_sigma = 0.0;      // additive white Gaussian noise, 8-bit levels
  double salt_pepper = 0.0;     // fraction of samples set to 0 or 255
  double blur_sigma = 0.0;      // Gaussian blur, pixels of the full frame
  bool any() const {
    return awgn_sigma > 0.0 || salt_pepper > 0.0 || blur_sigma > 0.0;
  }
};

// Degrades an 8-bit plane in place: blur first (a lens), then the additive
// and impulse noise (the sensor and the channel).  `scale` is the plane's
// width over the frame's (0.5 for subsampled chroma), applied to the blur.
// The same seed gives the same noise.
void add_noise(cv::Mat& plane, const NoiseSettings& settings,
               std::uint64_t seed, double scale = 1.0);

}  // namespace stableflow
