// The fixed camera's estimator on generated views with a known camera: a
// background of low contrast (a plain wall's) and an object of full
// contrast, up to half the view, that moves on its own.  The oracle is the
// camera the views were rendered with.
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "check.h"
#include "stableflow/fixed_camera_estimator.h"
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

TEST_MAIN()
