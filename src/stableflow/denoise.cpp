#include "denoise.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

namespace stableflow {

void denoise_analysis(const cv::Mat& in, cv::Mat& out, Denoiser kind) {
  if (in.empty() || kind == Denoiser::kNone) {
    out = in;
    return;
  }
  // `out` may still share `in`'s pixels from a kNone frame; the filters need
  // their own buffer.
  if (out.data == in.data) out.release();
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
    case Denoiser::kNlMeans:
      cv::fastNlMeansDenoising(in, out, 15.0f, 7, 21);
      break;
    case Denoiser::kNone:
      break;
  }
}

}  // namespace stableflow
