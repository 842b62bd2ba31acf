#include "synthetic_scene.h"

#include <opencv2/imgproc.hpp>
#include <cmath>

#include "shake.h"

namespace stableflow {

cv::Mat make_texture(const cv::Size& size, std::uint64_t seed) {
  SplitMix64 rng(seed);
  cv::Mat fine(size, CV_32F), coarse(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      fine.at<float>(y, x) = static_cast<float>(rng.uniform());
      coarse.at<float>(y, x) = static_cast<float>(rng.uniform());
    }
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 1.5);
  cv::GaussianBlur(coarse, coarse, cv::Size(0, 0), 6.0);
  cv::Mat mix = fine * 0.5 + coarse * 0.5;
  cv::normalize(mix, mix, 20, 235, cv::NORM_MINMAX);
  cv::Mat out;
  mix.convertTo(out, CV_8U);
  const int shapes = std::max(8, size.area() / 20000);
  for (int i = 0; i < shapes; ++i) {
    const cv::Point p(static_cast<int>(rng.uniform() * size.width),
                      static_cast<int>(rng.uniform() * size.height));
    const int r = 4 + static_cast<int>(rng.uniform() * 20);
    const int value = static_cast<int>(rng.uniform() * 255);
    if (i % 2)
      cv::rectangle(out, p, p + cv::Point(r, r), cv::Scalar(value), cv::FILLED);
    else
      cv::circle(out, p, r, cv::Scalar(value), cv::FILLED);
  }
  return out;
}

void render_view(const cv::Mat& scene, const Similarity& camera,
                 const cv::Size& frame_size, cv::Mat& frame) {
  // Scene point s (about the scene centre) appears at
  // q - c = R (s - sc) + d in the frame.
  const double ca = std::cos(camera.angle) * std::exp(camera.log_scale);
  const double sa = std::sin(camera.angle) * std::exp(camera.log_scale);
  const double scx = (scene.cols - 1) * 0.5, scy = (scene.rows - 1) * 0.5;
  const double cx = (frame_size.width - 1) * 0.5;
  const double cy = (frame_size.height - 1) * 0.5;
  const cv::Matx23d m(ca, -sa, cx + camera.dx - ca * scx + sa * scy,
                      sa, ca, cy + camera.dy - sa * scx - ca * scy);
  cv::warpAffine(scene, frame, cv::Mat(m), frame_size, cv::INTER_LINEAR,
                 cv::BORDER_REFLECT);
}

Similarity compose(const Similarity& first, const Similarity& second) {
  const double s = std::exp(second.log_scale);
  const double ca = std::cos(second.angle) * s, sa = std::sin(second.angle) * s;
  Similarity out;
  out.dx = ca * first.dx - sa * first.dy + second.dx;
  out.dy = sa * first.dx + ca * first.dy + second.dy;
  out.angle = first.angle + second.angle;
  out.log_scale = first.log_scale + second.log_scale;
  return out;
}

}  // namespace stableflow
