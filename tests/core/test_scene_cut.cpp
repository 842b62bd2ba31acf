// Scene cuts and extreme motion on rendered frames: the path restarts at a
// cut instead of carrying the old scene's correction, flat frames are never
// cuts, and motion the tracker cannot follow stays within the bounds and
// dies away once the camera is still.
#include <cmath>
#include <functional>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "check.h"
#include "stableflow/border.h"
#include "stableflow/scene_cut.h"
#include "stableflow/shake.h"
#include "stableflow/stabilizer.h"
#include "stableflow/synthetic_scene.h"

using namespace stableflow;

namespace {

const cv::Size kFrame(320, 240);
constexpr double kFps = 30.0;

const cv::Mat& scene_a() {
  static const cv::Mat s = make_texture(cv::Size(1024, 768), 5);
  return s;
}

const cv::Mat& scene_b() {
  static const cv::Mat s = make_texture(cv::Size(1024, 768), 11);
  return s;
}

Similarity shake(std::uint64_t seed, int frame) {
  ShakeSettings s;
  s.seed = seed;
  s.translation = 3.0;
  s.rotation = 0.2;
  return ShakeGenerator(s).at(frame / kFps);
}

cv::Mat view(const cv::Mat& scene, const Similarity& camera) {
  cv::Mat frame;
  render_view(scene, camera, kFrame, frame);
  return frame;
}

// Pushes frames 0 .. count - 1 (frame i shows picture(i)) and returns every
// result, the drained ones included.
std::vector<FrameResult> stabilize(int count,
                                   const std::function<cv::Mat(int)>& picture,
                                   const StabilizerSettings& s = {}) {
  Stabilizer stab(kFrame.width, kFrame.height, s);
  std::vector<FrameResult> out;
  for (int i = 0; i < count; ++i) {
    const cv::Mat frame = picture(i);
    stab.push({frame, PixelOrder::kGray}, i / kFps);
    while (auto r = stab.pop()) out.push_back(*r);
  }
  while (auto r = stab.pop(true)) out.push_back(*r);
  return out;
}

double magnitude(const Similarity& c) { return std::hypot(c.dx, c.dy); }

// Scene A, whose camera steps 18 px sideways just before the cut (so that
// the correction there is large), then scene B with a shake of its own.
constexpr int kCut = 45;
cv::Mat spliced(int i) {
  if (i >= kCut) return view(scene_b(), shake(21, i));
  Similarity camera = shake(9, i);
  camera.dx += 6.0 * std::clamp(i - 40, 0, 3);
  return view(scene_a(), camera);
}

}  // namespace

TEST(a_cut_restarts_the_path_with_no_carry_over) {
  const std::vector<FrameResult> r = stabilize(90, spliced);
  CHECK(r.size() == 90u);
  if (r.size() != 90u) return;
  for (int i = 0; i < 90; ++i) CHECK(r[i].scene_cut == (i == kCut));
  // The old scene still needed a large correction when it ended...
  CHECK_LT(6.0, magnitude(r[kCut - 1].correction));
  // ...and the new scene starts as a stream of its own would, owing nothing
  // to what the old one left.
  const std::vector<FrameResult> alone =
      stabilize(90 - kCut, [](int i) { return spliced(kCut + i); });
  for (int i = kCut; i < kCut + 10; ++i) {
    CHECK_LT(magnitude(r[i].correction - alone[i - kCut].correction), 0.5);
    CHECK_LT(std::fabs(r[i].correction.angle - alone[i - kCut].correction.angle),
             0.002);
  }
}

TEST(flat_frames_are_never_cuts_and_the_scene_after_them_is_compared) {
  SceneCutDetector d;
  const cv::Mat a = view(scene_a(), {});
  const cv::Mat black(kFrame, CV_8U, cv::Scalar(0));
  const cv::Mat white(kFrame, CV_8U, cv::Scalar(255));
  CHECK(!d.update(a, true));
  CHECK(!d.update(black, false));
  CHECK(!d.update(white, false));
  // The same scene, shifted, after the flat frames: no cut.
  CHECK(!d.update(view(scene_a(), {9, -7, 0, 0}), false));
  CHECK(!d.update(black, false));
  // Another scene after the flat frames: a cut.
  CHECK(d.update(view(scene_b(), {}), false));
}

TEST(a_tracked_frame_is_never_a_cut) {
  SceneCutDetector d;
  CHECK(!d.update(view(scene_a(), {}), true));
  CHECK(!d.update(view(scene_b(), {}), true));
  CHECK(d.update(view(scene_a(), {}), false));
  d.reset();
  CHECK(!d.update(view(scene_b(), {}), false));  // nothing to compare with
}

TEST(noise_after_a_scene_is_a_cut_and_noise_after_noise_is_not) {
  SceneCutDetector d;
  cv::Mat noise(kFrame, CV_8U);
  CHECK(!d.update(view(scene_a(), {}), true));
  cv::RNG(1).fill(noise, cv::RNG::UNIFORM, 0, 256);
  CHECK(d.update(noise, false));
  cv::RNG(2).fill(noise, cv::RNG::UNIFORM, 0, 256);
  CHECK(!d.update(noise, false));
}

// The detector's own count against OpenCV's calcHist over the same 32 bins
// of [0, 256), on pictures with even areas (bars), texture, noise, an odd
// width and a part of a larger image (rows not contiguous).
TEST(the_histogram_is_calc_hists_over_32_bins) {
  cv::Mat bars(kFrame, CV_8U);
  for (int x = 0; x < bars.cols; ++x) bars.col(x).setTo(cv::Scalar((x / 40) * 37 % 256));
  cv::Mat noise(cv::Size(321, 17), CV_8U);
  cv::RNG(3).fill(noise, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat texture = view(scene_a(), {});
  const cv::Mat part = texture(cv::Rect(3, 5, 157, 101));
  for (const cv::Mat* m : std::vector<const cv::Mat*>{&bars, &noise, &texture, &part}) {
    cv::Mat ours, theirs;
    normalised_histogram(*m, ours);
    const int channels[] = {0};
    const int bins[] = {32};
    const float range[] = {0, 256};
    const float* ranges[] = {range};
    cv::calcHist(m, 1, channels, cv::Mat(), theirs, 1, bins, ranges);
    theirs /= static_cast<double>(m->total());
    CHECK(ours.rows == 32 && ours.cols == 1 && ours.type() == CV_32F);
    CHECK(cv::norm(ours, theirs, cv::NORM_INF) < 1e-6);
    CHECK(std::fabs(cv::sum(ours)[0] - 1.0) < 1e-5);
  }
}

TEST(scene_span_stops_at_cuts) {
  const std::vector<bool> cut = {false, false, true, false, false, true};
  auto is_cut = [&](size_t i) { return bool(cut[i]); };
  CHECK((scene_span(6, 0, is_cut) == std::pair<size_t, size_t>(0, 2)));
  CHECK((scene_span(6, 1, is_cut) == std::pair<size_t, size_t>(0, 2)));
  CHECK((scene_span(6, 2, is_cut) == std::pair<size_t, size_t>(2, 5)));
  CHECK((scene_span(6, 4, is_cut) == std::pair<size_t, size_t>(2, 5)));
  CHECK((scene_span(6, 5, is_cut) == std::pair<size_t, size_t>(5, 6)));
}

// Frames 0-29: a swing of 100 px amplitude at 1 Hz (up to 21 px a frame,
// which the tracker follows, asking for more correction than allowed);
// 30-44: jumps of 200 px, which it cannot follow; then a still camera.
Similarity extreme_camera(int i) {
  if (i < 30) return {100.0 * std::sin(2 * M_PI * i / kFps), 0, 0.02 * (i % 2), 0};
  if (i < 45) return {i % 2 ? 200.0 : -200.0, i % 3 ? 60.0 : -60.0, 0, 0};
  return {};
}

TEST(extreme_motion_stays_within_the_bounds_and_recovers) {
  StabilizerSettings s;
  const std::vector<FrameResult> r = stabilize(
      150, [](int i) { return view(scene_a(), extreme_camera(i)); }, s);
  CHECK(r.size() == 150u);
  const CorrectionLimits l = correction_limits(kFrame.width, kFrame.height,
                                               s.max_shift, s.max_angle, s.model);
  double largest = 0.0;
  for (const FrameResult& f : r) {
    CHECK(std::isfinite(f.correction.dx) && std::isfinite(f.correction.dy) &&
          std::isfinite(f.correction.angle));
    CHECK(std::fabs(f.correction.dx) <= l.shift_x);
    CHECK(std::fabs(f.correction.dy) <= l.shift_y);
    CHECK(std::fabs(f.correction.angle) <= l.angle);
    if (f.index < 45) largest = std::max(largest, magnitude(f.correction));
  }
  // The swing pushed the correction well into the bend of its bound...
  CHECK_LT(0.5 * l.shift_x, largest);
  // ...and three seconds after the camera stopped it has died away.
  if (r.size() == 150u) {
    CHECK_LT(magnitude(r.back().correction), 0.1 * largest);
    CHECK_LT(std::fabs(r.back().correction.angle), 0.1 * l.angle);
  }
}

TEST_MAIN()
