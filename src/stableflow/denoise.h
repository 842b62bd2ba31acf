// Denoising of the analysis image (never of the output), the thesis'
// pre-processing step before motion estimation.
#pragma once

#include <opencv2/core.hpp>

namespace stableflow {

enum class Denoiser {
  kNone,
  kMedian,     // 3x3 median: removes salt and pepper, keeps edges
  kGaussian,   // sigma 1 px: lowers AWGN, softens corners
  kBilateral,  // 5 px, colour sigma 40: edge-preserving smoothing
  kNlMeans,    // OpenCV's fastNlMeansDenoising (7x7 patches in 21x21, h the
               // estimated noise sigma), in place of BM3D, which Debian's
               // OpenCV does not build
};

// The standard deviation of the noise in an 8-bit gray image, in levels.
double estimate_noise_sigma(const cv::Mat& gray);

// Writes the denoised `in` to `out` (distinct buffers; kNone copies the
// header only, and a later filter never writes into pixels `out` does not
// own).
void denoise_analysis(const cv::Mat& in, cv::Mat& out, Denoiser kind);

}  // namespace stableflow
