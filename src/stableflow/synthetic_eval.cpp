#include "synthetic_eval.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "synthetic_scene.h"

namespace stableflow {

namespace {

constexpr double kPi = 3.14159265358979323846;

double pan_velocity(double t, double speed, double seconds) {
  const double start = 2.0, stop = 0.8 * seconds, ramp = 0.5;
  if (t < start || t > stop) return 0.0;
  if (t < start + ramp)
    return speed * 0.5 * (1 - std::cos(kPi * (t - start) / ramp));
  if (t > stop - ramp)
    return speed * 0.5 * (1 - std::cos(kPi * (stop - t) / ramp));
  return speed;
}

// The pan's offset at each frame (midpoint rule on a fine grid).
std::vector<double> pan_offsets(const SyntheticClip& clip, int frames) {
  std::vector<double> out;
  double x = 0.0, t = 0.0;
  const double h = 1e-3;
  for (int i = 0; i < frames; ++i) {
    const double target = i / clip.fps;
    for (; t + h <= target; t += h)
      x += pan_velocity(t + h / 2, clip.pan_speed, clip.seconds) * h;
    out.push_back(x);
  }
  return out;
}

struct Split {
  double jitter_rms = 0.0;
  double drift_max = 0.0;
  double wander = 0.0;  // the slow part's range from `settled` on
};

Split split(const std::vector<double>& v, int radius, long settled) {
  Split s;
  double slow_min = INFINITY, slow_max = -INFINITY;
  double sum2 = 0.0;
  const long n = static_cast<long>(v.size());
  for (long i = 0; i < n; ++i) {
    double sum = 0.0;
    int count = 0;
    for (long j = std::max(0L, i - radius); j <= std::min(n - 1, i + radius); ++j) {
      sum += v[j];
      ++count;
    }
    const double slow = sum / count;
    sum2 += (v[i] - slow) * (v[i] - slow);
    s.drift_max = std::max(s.drift_max, std::fabs(slow));
    if (i >= settled) {
      slow_min = std::min(slow_min, slow);
      slow_max = std::max(slow_max, slow);
    }
  }
  s.jitter_rms = n ? std::sqrt(sum2 / n) : 0.0;
  s.wander = slow_max >= slow_min ? slow_max - slow_min : 0.0;
  return s;
}

}  // namespace

SyntheticVideo::SyntheticVideo(const SyntheticClip& clip, cv::Mat scene)
    : clip_(clip),
      shake_(clip.shake),
      pan_(pan_offsets(clip,
                       static_cast<int>(std::lround(clip.seconds * clip.fps)))) {
  const double travel = pan_.empty() ? 0.0 : std::fabs(pan_.back());
  const cv::Size need(clip.width + static_cast<int>(travel) + 200,
                      clip.height + 200);
  if (scene.empty()) {
    scene_ = make_texture(need, 11);
  } else {
    // Tile a photo that is too small (mirrored, so the seams are smooth).
    cv::Mat tiled = scene;
    while (tiled.cols < need.width || tiled.rows < need.height) {
      cv::Mat flipped, wide, tall;
      cv::flip(tiled, flipped, 1);
      cv::hconcat(tiled, flipped, wide);
      cv::flip(wide, flipped, 0);
      cv::vconcat(wide, flipped, tall);
      tiled = tall;
    }
    scene_ = tiled(cv::Rect(0, 0, need.width, need.height)).clone();
  }
  if (clip.moving_object) {
    // At most the scene's height (the frame's plus its margin).
    const int side = std::clamp(
        static_cast<int>(std::lround(clip.height * clip.object_side)), 1,
        need.height);
    object_ = make_texture(cv::Size(side, side), 23);
  }
}

Similarity SyntheticVideo::render(int i, cv::Mat& frame) const {
  const double t = i / clip_.fps;
  const double travel = pan_.empty() ? 0.0 : std::fabs(pan_.back());
  Similarity camera;
  camera.dx = travel / 2 - pan_[i];  // the scene moves left as we pan right
  const Similarity shake = shake_.at(t);
  if (!object_.empty()) {
    // The object moves across the scene (not with the camera): draw it into
    // a copy of the scene, so that it shakes with the background.
    cv::Mat scene = scene_.clone();
    const double u = std::fmod(t / std::max(clip_.seconds, 1e-9), 1.0);
    const int x = static_cast<int>((scene.cols - object_.cols) * u);
    const int y = (scene.rows - object_.rows) / 2;
    object_.copyTo(scene(cv::Rect(x, y, object_.cols, object_.rows)));
    render_view(scene, compose(camera, shake), cv::Size(clip_.width, clip_.height),
                frame);
  } else {
    render_view(scene_, compose(camera, shake),
                cv::Size(clip_.width, clip_.height), frame);
  }
  if (clip_.noise.any()) add_noise(frame, clip_.noise, clip_.shake.seed * 7919 + i);
  return shake;
}

SyntheticScore run_synthetic(const SyntheticClip& clip,
                             const StabilizerSettings& settings) {
  SyntheticScore score;
  const SyntheticVideo video(clip);
  const int frames = video.frames();
  Stabilizer stabilizer(clip.width, clip.height, settings);
  std::vector<Similarity> shakes;
  std::vector<FrameResult> results;
  cv::Mat frame;
  auto collect = [&](bool draining) {
    while (auto r = stabilizer.pop(draining)) results.push_back(*r);
  };
  for (int i = 0; i < frames; ++i) {
    shakes.push_back(video.render(i, frame));
    stabilizer.push({frame, PixelOrder::kGray}, i / clip.fps);
    collect(false);
  }
  collect(true);
  score.frames_in = frames;
  score.frames_out = static_cast<int>(results.size());
  if (score.frames_out != frames) return score;

  std::vector<double> in_x, in_y, in_a, out_x, out_y, out_a;
  for (int i = 0; i < frames; ++i) {
    const Similarity e = compose(shakes[i], results[i].correction);
    in_x.push_back(shakes[i].dx);
    in_y.push_back(shakes[i].dy);
    in_a.push_back(shakes[i].angle * 180 / kPi);
    out_x.push_back(e.dx);
    out_y.push_back(e.dy);
    out_a.push_back(e.angle * 180 / kPi);
  }
  const int radius = static_cast<int>(std::lround(clip.fps / 2));
  const long settled = std::lround(2.0 * clip.fps);
  const Split ix = split(in_x, radius, settled), iy = split(in_y, radius, settled);
  const Split ox = split(out_x, radius, settled), oy = split(out_y, radius, settled);
  const Split ia = split(in_a, radius, settled), oa = split(out_a, radius, settled);
  score.jitter_in_px = std::hypot(ix.jitter_rms, iy.jitter_rms);
  score.jitter_out_px = std::hypot(ox.jitter_rms, oy.jitter_rms);
  score.jitter_in_deg = ia.jitter_rms;
  score.jitter_out_deg = oa.jitter_rms;
  score.drift_max_px = std::max(ox.drift_max, oy.drift_max);
  score.drift_max_deg = oa.drift_max;
  score.wander_in_px = std::max(ix.wander, iy.wander);
  score.wander_out_px = std::max(ox.wander, oy.wander);
  double inverse_sum = 0.0;
  score.zoom = 1.0;
  for (const FrameResult& r : results) {
    score.zoom = std::max(score.zoom, r.zoom);
    inverse_sum += 1.0 / r.zoom;
    score.uncovered += r.uncovered / frames;
  }
  score.cropping = inverse_sum / frames;
  return score;
}

}  // namespace stableflow
