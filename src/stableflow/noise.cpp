#include "noise.h"

#include <opencv2/imgproc.hpp>

namespace stableflow {

void add_noise(cv::Mat& plane, const NoiseSettings& s, std::uint64_t seed,
               double scale) {
  if (plane.empty() || plane.depth() != CV_8U) return;
  if (s.blur_sigma > 0.0) {
    const double sigma = s.blur_sigma * scale;
    if (sigma > 0.05)
      cv::GaussianBlur(plane, plane, cv::Size(0, 0), sigma, sigma,
                       cv::BORDER_REPLICATE);
  }
  // cv::RNG is a fixed multiply-with-carry generator: the same numbers on
  // every platform for a given seed.
  cv::RNG rng(seed ? seed : 0x5EEDull);
  if (s.awgn_sigma > 0.0) {
    cv::Mat noise(plane.size(), CV_MAKETYPE(CV_16S, plane.channels()));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, s.awgn_sigma);
    cv::Mat sum;
    plane.convertTo(sum, noise.type());
    sum += noise;
    sum.convertTo(plane, plane.type());  // saturates to 0..255
  }
  if (s.salt_pepper > 0.0) {
    const int samples_per_row = plane.cols * plane.channels();
    for (int y = 0; y < plane.rows; ++y) {
      unsigned char* row = plane.ptr<unsigned char>(y);
      for (int x = 0; x < samples_per_row; ++x) {
        if (rng.uniform(0.0, 1.0) < s.salt_pepper)
          row[x] = rng.uniform(0, 2) ? 255 : 0;
      }
    }
  }
}

}  // namespace stableflow
