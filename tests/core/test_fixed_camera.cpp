// The fixed camera's estimator on generated views with a known camera: a
// background of low contrast (a plain wall's) and an object of full
// contrast, up to half the view, that moves on its own.  The oracle is the
// camera the views were rendered with.
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "check.h"
#include "stableflow/fixed_camera_estimator.h"
#include "stableflow/stabilizer.h"
#include "stableflow/synthetic_scene.h"

using namespace stableflow;

namespace {

const cv::Size kSize(480, 270);

struct Scene {
  cv::Mat background;  // larger than the view, low contrast
  cv::Mat object;      // full contrast
};

Scene make_scene() {
  Scene s;
  const cv::Mat texture = make_texture(cv::Size(700, 500), 41);
  texture.convertTo(s.background, -1, 0.3, 90);
  s.object = make_texture(cv::Size(240, 270), 42);
  return s;
}

// The view of a camera at `camera` with the object's left edge at x.
cv::Mat view(const Scene& s, const Similarity& camera, double object_x) {
  cv::Mat frame;
  render_view(s.background, camera, kSize, frame);
  const int x = static_cast<int>(std::lround(object_x));
  const cv::Rect inside = cv::Rect(x, 0, s.object.cols, s.object.rows) &
                          cv::Rect(0, 0, kSize.width, kSize.height);
  if (inside.area() > 0)
    s.object(inside - cv::Point(x, 0)).copyTo(frame(inside));
  return frame;
}

// Where the estimator puts the camera against the truth, frame by frame.
struct Followed {
  double worst_px = 0;  // largest distance of the pose from the truth
  double rms_px = 0;
  int unknown = 0;      // frames whose motion was unknown
};

template <typename Camera, typename ObjectX>
Followed follow(int frames, Camera camera, ObjectX object_x) {
  const Scene scene = make_scene();
  FixedCameraEstimator estimator;
  Followed f;
  const Similarity start = camera(0);
  double sum2 = 0;
  for (int t = 0; t < frames; ++t) {
    const MotionEstimate e = estimator.estimate(view(scene, camera(t), object_x(t)));
    if (t == 0) continue;
    f.unknown += !e.valid;
    const Similarity truth = camera(t) - start;
    const double d = std::hypot(estimator.pose().dx - truth.dx,
                                estimator.pose().dy - truth.dy);
    f.worst_px = std::max(f.worst_px, d);
    sum2 += d * d;
  }
  f.rms_px = std::sqrt(sum2 / (frames - 1));
  return f;
}

}  // namespace

// Half the view an object that crosses it, slowly (under the agreement
// band a frame) or fast: the camera did not move, and the pose must not
// move at all (the held pose is exact: 1e-6 px is rounding).
TEST(a_still_camera_is_held_while_an_object_covers_half_the_view) {
  for (double speed : {0.3, 1.5, 4.0}) {
    const Followed f = follow(
        90, [](int) { return Similarity(); },
        [speed](int t) { return 20.0 + speed * t; });
    std::printf("  object at %.1f px a frame: pose off by %.6f px at most, "
                "%d frames unknown\n", speed, f.worst_px, f.unknown);
    CHECK_LT(f.worst_px, 1e-6);
    CHECK(f.unknown == 0);
  }
}

// A mast's sway (1 Hz at 30 fps, 1% of the width, with a slight turn)
// while the object crosses: the pose is the sway's.
TEST(a_swaying_camera_is_followed_and_the_object_is_not) {
  const auto sway = [](int t) {
    const double phase = 2 * 3.14159265358979 * t / 30.0;
    Similarity c;
    c.dx = 4.8 * std::sin(phase);
    c.dy = 2.0 * std::sin(0.7 * phase);
    c.angle = 0.002 * std::sin(phase);
    return c;
  };
  const Followed f = follow(120, sway, [](int t) { return 10.0 + 2.0 * t; });
  std::printf("  sway of 4.8 px: pose off by %.3f px RMS, %.3f at most, %d "
              "frames unknown\n", f.rms_px, f.worst_px, f.unknown);
  CHECK_LT(f.rms_px, 0.1);
  CHECK_LT(f.worst_px, 0.3);
  CHECK(f.unknown == 0);
}

// A knock: the camera's aim jumps by (12, -6) px and stays, the object
// still moving: the pose takes the new aim.
TEST(a_knocked_camera_takes_its_new_aim) {
  const auto knocked = [](int t) {
    Similarity c;
    if (t >= 40) c.dx = 12.0, c.dy = -6.0;
    return c;
  };
  const Scene scene = make_scene();
  FixedCameraEstimator estimator;
  for (int t = 0; t < 70; ++t)
    estimator.estimate(view(scene, knocked(t), 30.0 + 1.5 * t));
  std::printf("  after the knock: pose (%.3f, %.3f) px\n", estimator.pose().dx,
              estimator.pose().dy);
  CHECK_NEAR(estimator.pose().dx, 12.0, 0.1);
  CHECK_NEAR(estimator.pose().dy, -6.0, 0.1);
}

// A background much fainter than the object (12% of the texture's
// contrast; the object full, over the middle third, moving by (3, -2) px a
// frame): a corner search relative to the frame's best corner would find
// the object alone; the search cell by cell finds the background too, and
// the camera stays where it was.
TEST(a_moving_object_over_a_faint_background_leaves_the_camera_still) {
  const cv::Mat texture = make_texture(cv::Size(900, 700), 31);
  cv::Mat faint;
  texture.convertTo(faint, -1, 0.12, 112);
  const cv::Rect object(200, 80, 213, 240);
  FixedCameraEstimator estimator;
  double worst = 0;
  for (int t = 0; t <= 20; ++t) {
    cv::Mat frame = faint(cv::Rect(0, 0, 640, 360)).clone();
    texture(cv::Rect(300, 300, object.width, object.height))
        .copyTo(frame(object + cv::Point(3 * t, -2 * t)));
    estimator.estimate(frame);
    worst = std::max(worst, std::hypot(estimator.pose().dx, estimator.pose().dy));
  }
  std::printf("  pose off still by %.3f px at most\n", worst);
  CHECK(worst < 0.2);
}

// The stabilizer at its defaults (the plan; auto_tripod on) over the
// generated views: every frame's result.
template <typename Camera, typename ObjectX>
std::vector<FrameResult> stabilize_views(int frames, bool auto_tripod,
                                         Camera camera, ObjectX object_x) {
  const Scene scene = make_scene();
  StabilizerSettings settings;
  settings.smoother = Smoother::kPlan;
  settings.auto_tripod = auto_tripod;
  Stabilizer stabilizer(kSize.width, kSize.height, settings);
  std::vector<FrameResult> out;
  for (int t = 0; t < frames; ++t) {
    const cv::Mat frame = view(scene, camera(t), object_x(t));
    stabilizer.push({frame, PixelOrder::kGray}, t / 30.0);
    while (auto r = stabilizer.pop()) out.push_back(*r);
  }
  while (auto r = stabilizer.pop(true)) out.push_back(*r);
  return out;
}

// The output's motion a frame from `first` on: the change of the
// correction at the frame's centre (on a still camera, all of it is added).
double correction_change(const std::vector<FrameResult>& out, size_t first) {
  double sum = 0;
  for (size_t i = first + 1; i < out.size(); ++i)
    sum += std::hypot(out[i].correction.dx - out[i - 1].correction.dx,
                      out[i].correction.dy - out[i - 1].correction.dy);
  return sum / (out.size() - first - 1);
}

// A still camera, and after a second an object enters and crosses until
// it covers over half the view: untold (no tripod), the stabilizer finds
// the camera still within the cue's window (15 frames) and adds nothing
// while the object passes.  Without the cue it follows the object: the
// measure sees that.
TEST(an_untold_still_camera_is_held_while_an_object_covers_half_the_view) {
  const auto still = [](int) { return Similarity(); };
  const auto crossing = [](int t) { return t < 30 ? 1000.0 : 480.0 - 2.5 * (t - 30); };
  const std::vector<FrameResult> held = stabilize_views(150, true, still, crossing);
  const std::vector<FrameResult> followed = stabilize_views(150, false, still, crossing);
  int first_held = -1;
  for (const FrameResult& r : held)
    if (r.held_still) { first_held = static_cast<int>(r.index); break; }
  const double added = correction_change(held, 30);
  const double added_without = correction_change(followed, 30);
  std::printf("  held from frame %d; correction change %.4f px a frame "
              "(without the cue %.3f)\n", first_held, added, added_without);
  CHECK(first_held > 0 && first_held <= 30);
  CHECK_LT(added, 0.01);
  CHECK(added_without > 0.05);
}

// A camera that moves is never taken for a still one: a hand's shake
// (sways of 0.4 s and 1.3 s, a few px) with the object crossing.
TEST(a_shaking_camera_is_never_taken_for_a_still_one) {
  const auto shaking = [](int t) {
    Similarity c;
    c.dx = 4.0 * std::sin(2 * 3.14159265358979 * t / 12.0) +
           2.0 * std::sin(2 * 3.14159265358979 * t / 40.0);
    c.dy = 3.0 * std::sin(2 * 3.14159265358979 * t / 17.0);
    return c;
  };
  const std::vector<FrameResult> out = stabilize_views(
      120, true, shaking, [](int t) { return 400.0 - 2.0 * t; });
  int held = 0;
  for (const FrameResult& r : out) held += r.held_still;
  std::printf("  frames held still: %d of %zu\n", held, out.size());
  CHECK(held == 0);
}

// Taken for still, a camera that starts to pan slowly (0.15 px a frame,
// under the cue's still motion) or then shakes is measured all the while:
// the measured path stays on the rendered camera's, across the switch back
// to frame-to-frame measuring.
TEST(a_held_camera_that_starts_to_move_is_measured_across_the_switch) {
  const auto moving = [](int t) {
    Similarity c;
    if (t >= 40) c.dx = 0.15 * (t - 40);  // a slow pan ...
    if (t >= 100) {                        // ... then a hand's shake
      const double u = t - 100;
      c.dx += 4.0 * std::sin(2 * 3.14159265358979 * u / 12.0);
      c.dy = 3.0 * std::sin(2 * 3.14159265358979 * u / 17.0);
    }
    return c;
  };
  const std::vector<FrameResult> out =
      stabilize_views(150, true, moving, [](int) { return 1000.0; });
  int held_at_60 = out.size() > 60 && out[60].held_still;
  int released = -1;
  double worst = 0;
  for (const FrameResult& r : out) {
    if (released < 0 && r.index > 60 && !r.held_still)
      released = static_cast<int>(r.index);
    const Similarity truth = moving(static_cast<int>(r.index)) - moving(0);
    worst = std::max(worst, std::hypot(r.measured_path.dx - truth.dx,
                                       r.measured_path.dy - truth.dy));
  }
  std::printf("  held at frame 60: %d; released at frame %d; measured path "
              "off the camera's by %.3f px at most\n", held_at_60, released, worst);
  CHECK(held_at_60 == 1);
  CHECK(released > 100 && released <= 112);
  CHECK_LT(worst, 0.5);
}

TEST_MAIN()
