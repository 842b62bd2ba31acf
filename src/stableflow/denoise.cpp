#include "denoise.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

namespace stableflow {

double estimate_noise_sigma(const cv::Mat& gray) {
  // Immerkaer (1996): the image's response to a mask that cancels smooth
  // content and linear gradients is mostly noise; its mean absolute value,
  // scaled, is the noise standard deviation.
  if (gray.cols < 3 || gray.rows < 3) return 0.0;
  static const cv::Matx33f mask(1, -2, 1, -2, 4, -2, 1, -2, 1);
  cv::Mat response;
  cv::filter2D(gray, response, CV_32F, mask);
  const cv::Rect inner(1, 1, gray.cols - 2, gray.rows - 2);
  const double sum = cv::norm(response(inner), cv::NORM_L1);
  return std::sqrt(CV_PI / 2) * sum / (6.0 * inner.area());
}

void denoise_analysis(const cv::Mat& in, cv::Mat& out, Denoiser kind) {
  if (in.empty() || kind == Denoiser::kNone) {
    out = in;
    return;
  }
  // After a kNone frame `out` is a header over that frame's pixels: the
  // caller's (in the element a video frame, unmapped and recycled since) or
  // a buffer shared with `in`.  The filters reuse a destination of the right
  // size and type, so they would write there: they get a buffer of their own
  // unless `out` alone owns the one it has.
  if (out.u == nullptr || out.u->refcount > 1 || out.data == in.data)
    out.release();
  switch (kind) {
    case Denoiser::kMedian:
      cv::medianBlur(in, out, 3);
      break;
    case Denoiser::kGaussian:
      cv::GaussianBlur(in, out, cv::Size(0, 0), 1.0);
      break;
    case Denoiser::kBilateral:
      cv::bilateralFilter(in, out, 5, 40, 5);
      break;
    case Denoiser::kNlMeans: {
      // The filter strength must follow the noise: with h far below the
      // noise's sigma every other patch looks unrelated and nothing is
      // averaged.
      const float h = static_cast<float>(
          std::clamp(estimate_noise_sigma(in), 3.0, 150.0));
      cv::fastNlMeansDenoising(in, out, h, 7, 21);
      break;
    }
    case Denoiser::kNone:
      break;
  }
}

}  // namespace stableflow
