// Bounds on the correction, the crop zoom that hides borders, and the warp.
#include <cmath>

#include "check.h"
#include "stableflow/border.h"
#include "stableflow/shake.h"
#include "stableflow/warper.h"

using namespace stableflow;

TEST(limits_from_fraction_and_pixels) {
  const CorrectionLimits f =
      correction_limits(640, 360, 0.05, 2.0, MotionModel::kRigid);
  CHECK_NEAR(f.shift_x, 32.0, 1e-12);
  CHECK_NEAR(f.shift_y, 18.0, 1e-12);
  CHECK_NEAR(f.angle, 2.0 * 3.14159265358979323846 / 180, 1e-12);
  CHECK_NEAR(f.log_scale, 0.0, 0);
  const CorrectionLimits p =
      correction_limits(640, 360, 20, 2.0, MotionModel::kTranslation);
  CHECK_NEAR(p.shift_x, 20.0, 0);
  CHECK_NEAR(p.shift_y, 20.0, 0);
  CHECK_NEAR(p.angle, 0.0, 0);
}

TEST(bound_is_identity_below_knee_and_never_exceeds_limit) {
  CorrectionLimits l;
  l.shift_x = 10;
  l.shift_y = 10;
  l.angle = 0.02;
  Similarity c;
  c.dx = 4.0;
  c.dy = -4.9;
  CHECK_NEAR(bound_correction(c, l).dx, 4.0, 0);
  CHECK_NEAR(bound_correction(c, l).dy, -4.9, 0);
  double previous = 0.0;
  for (double v = 0; v < 1000; v += 0.5) {
    c.dx = v;
    const double b = bound_correction(c, l).dx;
    CHECK(b <= 10.0);
    CHECK(b >= previous);  // monotonic: no reversal at the limit
    previous = b;
  }
  c.dx = NAN;
  CHECK_NEAR(bound_correction(c, l).dx, 0.0, 0);
}

TEST(crop_zoom_leaves_no_border_for_any_allowed_correction) {
  const int w = 320, h = 180;
  for (MotionModel model : {MotionModel::kRigid, MotionModel::kSimilarity}) {
    const CorrectionLimits l = correction_limits(w, h, 0.06, 2.0, model);
    const double zoom = crop_zoom(l, w, h);
    // 6% shift each way and 2 degrees on a 16:9 frame: about 1.2 to 1.3.
    CHECK(zoom > 1.1 && zoom < 1.35);
    const cv::Mat white(h, w, CV_8U, cv::Scalar(255));
    cv::Mat out(h, w, CV_8U);
    // The extreme corners of the allowed set.
    for (int sx : {-1, 1})
      for (int sy : {-1, 1})
        for (int sa : {-1, 1})
          for (int ss : {-1, 1}) {
            Similarity c;
            c.dx = sx * l.shift_x;
            c.dy = sy * l.shift_y;
            c.angle = sa * l.angle;
            c.log_scale = ss * l.log_scale;
            warp_plane(white, out,
                       plane_warp_matrix(c, zoom, {w, h}, {w, h}),
                       BorderMode::kBlack, cv::Scalar(0));
            // Bilinear blending at the very edge may touch a border pixel by
            // a fraction: no pixel may be darker than half.
            double minimum;
            cv::minMaxLoc(out, &minimum);
            CHECK(minimum > 127);
          }
  }
}

namespace {

// The darkest pixel of a white frame warped by `c` at `zoom` with black
// borders: above 127 when no border shows.
double darkest_after_warp(const Similarity& c, double zoom, int w, int h) {
  const cv::Mat white(h, w, CV_8U, cv::Scalar(255));
  cv::Mat out(h, w, CV_8U);
  warp_plane(white, out, plane_warp_matrix(c, zoom, {w, h}, {w, h}),
             BorderMode::kBlack, cv::Scalar(0));
  double minimum;
  cv::minMaxLoc(out, &minimum);
  return minimum;
}

}  // namespace

TEST(needed_zoom_is_just_enough_for_each_correction) {
  const int w = 320, h = 180;
  const CorrectionLimits l =
      correction_limits(w, h, 0.06, 2.0, MotionModel::kSimilarity);
  const double ceiling = crop_zoom(l, w, h);
  CHECK_NEAR(needed_zoom(Similarity(), w, h, ceiling), 1.0, 1e-12);
  cv::RNG rng(5);
  for (int i = 0; i < 200; ++i) {
    const Similarity c{rng.uniform(-l.shift_x, l.shift_x),
                       rng.uniform(-l.shift_y, l.shift_y),
                       rng.uniform(-l.angle, l.angle),
                       rng.uniform(-l.log_scale, l.log_scale)};
    const double zoom = needed_zoom(c, w, h, ceiling);
    CHECK(zoom >= 1.0 && zoom <= ceiling + 1e-9);
    CHECK(darkest_after_warp(c, zoom, w, h) > 127);
    // Minimal: a little less zoom shows a border (a correction that needs
    // more than 1% zoom opens more than a pixel without it).
    if (zoom > 1.01) CHECK(darkest_after_warp(c, zoom * 0.99, w, h) <= 127);
  }
}

TEST(needed_zoom_stops_at_the_ceiling) {
  Similarity far;
  far.dx = 400;  // more than the frame's width: no zoom can hide it
  CHECK_NEAR(needed_zoom(far, 320, 180, 1.3), 1.3, 1e-12);
}

TEST(adaptive_zoom_meets_every_need_without_a_jump) {
  AdaptiveZoom zoom(30.0);
  // A need of 1.12 appears 6 frames ahead, is met there, then goes away.
  std::vector<double> needs_at(40, 1.0);
  for (int i = 10; i < 14; ++i) needs_at[i] = 1.12;
  const size_t ahead = 6;
  double previous = 1.0, largest_step = 0.0;
  for (size_t t = 0; t < needs_at.size(); ++t) {
    std::vector<double> needs;
    for (size_t j = 0; j <= ahead && t + j < needs_at.size(); ++j)
      needs.push_back(needs_at[t + j]);
    const double z = zoom.next(needs.data(), needs.size());
    CHECK(z >= needs_at[t] - 1e-12);
    largest_step = std::max(largest_step, std::fabs(z - previous));
    if (t > 13) CHECK(z < previous || z == 1.0);  // relaxing...
    if (t == 14) CHECK(z > 1.11);                 // ...slowly
    previous = z;
  }
  // Rising 0.12 over the 7 frames it saw coming: 0.12 / 7 a frame.
  CHECK_NEAR(largest_step, 0.12 / 7, 1e-9);
  zoom.reset();
  CHECK_NEAR(zoom.zoom(), 1.0, 0);
}

TEST(identity_correction_is_a_bit_exact_copy) {
  cv::Mat src(37, 53, CV_8UC3);
  cv::RNG(1).fill(src, cv::RNG::UNIFORM, 0, 256);
  cv::Mat dst(37, 53, CV_8UC3, cv::Scalar::all(0));
  warp_plane(src, dst, plane_warp_matrix({}, 1.0, {53, 37}, {53, 37}),
             BorderMode::kBlack, cv::Scalar());
  CHECK(cv::norm(src, dst, cv::NORM_INF) == 0);
}

TEST(translation_moves_content_the_right_way) {
  cv::Mat src(60, 80, CV_8U, cv::Scalar(0));
  src.at<unsigned char>(30, 40) = 255;
  cv::Mat dst(60, 80, CV_8U);
  Similarity c;
  c.dx = 5;
  c.dy = -3;
  warp_plane(src, dst, plane_warp_matrix(c, 1.0, {80, 60}, {80, 60}),
             BorderMode::kBlack, cv::Scalar(0));
  CHECK(dst.at<unsigned char>(27, 45) == 255);
}

TEST(chroma_plane_moves_with_luma) {
  // A half-size plane must move by half the pixels, same angle.
  Similarity c;
  c.dx = 8;
  c.dy = 4;
  c.angle = 0.01;
  const cv::Matx23d full = plane_warp_matrix(c, 1.0, {640, 360}, {640, 360});
  const cv::Matx23d half = plane_warp_matrix(c, 1.0, {640, 360}, {320, 180});
  // Map the luma point (100, 50) and its chroma counterpart (50, 25).
  const double lx = full(0, 0) * 100 + full(0, 1) * 50 + full(0, 2);
  const double hx = half(0, 0) * 49.75 + half(0, 1) * 24.75 + half(0, 2);
  CHECK_NEAR(2 * hx + 0.5, lx, 0.05);
}

TEST(uncovered_share_is_the_part_of_the_output_with_no_input) {
  const cv::Size size(640, 360);
  CHECK(uncovered_share(plane_warp_matrix({}, 1.0, size, size), size) == 0.0);
  Similarity c;
  c.dx = 64;  // a tenth of the width uncovered on the left
  CHECK_NEAR(uncovered_share(plane_warp_matrix(c, 1.0, size, size), size), 0.1,
             0.02);
  // The zoom a correction needs covers it, exactly at that zoom too, where
  // the warped outline touches the frame's.
  cv::RNG rng(7);
  for (int i = 0; i < 2000; ++i) {
    Similarity r;
    r.dx = rng.uniform(-40.0, 40.0);
    r.dy = rng.uniform(-25.0, 25.0);
    r.angle = rng.uniform(-0.05, 0.05);
    const double z = needed_zoom(r, 640, 360, 2.0);
    const double u = uncovered_share(plane_warp_matrix(r, z, size, size), size);
    CHECK_LT(u, 1e-3);
    if (u >= 1e-3) break;  // one report is enough
  }
  Similarity tiny;
  tiny.dx = 1e-5;
  CHECK_LT(uncovered_share(plane_warp_matrix(tiny, 1.0, size, size), size), 1e-4);
  // A small rotation a about the centre uncovers a thin triangle along
  // each half of each side: (w^2 + h^2) a / 4 in all, 2.04% of a 640x360
  // frame at 2 degrees.
  Similarity turned;
  turned.angle = 2.0 * 3.14159265358979 / 180.0;
  const double u = uncovered_share(plane_warp_matrix(turned, 1.0, size, size), size);
  CHECK_NEAR(u, (640.0 * 640 + 360.0 * 360) * turned.angle / (4 * 640 * 360), 0.001);
}

TEST(fill_keeps_the_previous_output_where_the_correction_uncovers) {
  const cv::Size size(80, 60);
  cv::Mat first(size, CV_8U), second(size, CV_8U), out(size, CV_8U);
  cv::RNG(3).fill(first, cv::RNG::UNIFORM, 0, 256);
  cv::RNG(4).fill(second, cv::RNG::UNIFORM, 0, 256);
  PreviousFrameFill fill;
  Similarity still, moved;
  moved.dx = 6;  // uncovers the six columns on the left
  // The first frame has no previous output: the edge is replicated.
  fill.warp(0, first, out, plane_warp_matrix(moved, 1.0, size, size), false);
  for (int x = 0; x < 6; ++x)
    CHECK(cv::norm(out.col(x), first.col(0), cv::NORM_INF) == 0);
  // Next, a still frame (a plain copy), then the moved one: its left
  // columns are the still frame's, the rest the moved picture.
  fill.warp(0, first, out, plane_warp_matrix(still, 1.0, size, size), false);
  fill.warp(0, second, out, plane_warp_matrix(moved, 1.0, size, size), false);
  CHECK(cv::norm(out.colRange(0, 5), first.colRange(0, 5), cv::NORM_INF) == 0);
  CHECK(cv::norm(out.colRange(7, 80), second.colRange(1, 74), cv::NORM_INF) == 0);
  // After a restart (a scene cut) the old picture is not used.
  fill.warp(0, second, out, plane_warp_matrix(moved, 1.0, size, size), true);
  CHECK(cv::norm(out.colRange(0, 5), first.colRange(0, 5), cv::NORM_INF) > 0);
  // A plane of another size starts afresh (a flat picture replicated stays
  // flat, where a fill from the old plane would not).
  cv::Mat smaller(30, 40, CV_8U, cv::Scalar(128)), smaller_out(30, 40, CV_8U);
  fill.warp(0, smaller, smaller_out,
            plane_warp_matrix(moved, 1.0, size, smaller.size()), false);
  CHECK(cv::norm(smaller_out, smaller, cv::NORM_INF) == 0);
}

TEST(fill_restarts_each_plane_on_its_own) {
  // Two planes (luma and a chroma plane) through a restart: the frame of
  // the restart becomes both planes' history, whichever plane comes last.
  const cv::Size luma(80, 60), chroma(40, 30);
  cv::Mat a0(luma, CV_8U, cv::Scalar(10)), a1(chroma, CV_8U, cv::Scalar(20));
  cv::Mat b0(luma, CV_8U, cv::Scalar(30)), b1(chroma, CV_8U, cv::Scalar(40));
  cv::Mat c0(luma, CV_8U, cv::Scalar(50)), c1(chroma, CV_8U, cv::Scalar(60));
  cv::Mat out0(luma, CV_8U), out1(chroma, CV_8U);
  PreviousFrameFill fill;
  Similarity still, moved;
  moved.dx = 8;
  auto frame = [&](const cv::Mat& p0, const cv::Mat& p1, const Similarity& c,
                   bool restart) {
    fill.warp(0, p0, out0, plane_warp_matrix(c, 1.0, luma, luma), restart);
    fill.warp(1, p1, out1, plane_warp_matrix(c, 1.0, luma, chroma), restart);
  };
  frame(a0, a1, still, false);
  frame(b0, b1, still, true);  // a cut: b is the new scene
  frame(c0, c1, moved, false);
  // The uncovered left columns show b in both planes.
  CHECK(out0.at<unsigned char>(30, 2) == 30);
  CHECK(out1.at<unsigned char>(15, 1) == 40);
  CHECK(out0.at<unsigned char>(30, 40) == 50);
}

TEST(fill_handles_the_largest_and_smallest_planes) {
  // Sides up to 32766 pixels (the element's limit) and down to one pixel:
  // no exception from OpenCV, every pixel written.
  Similarity moved;
  moved.dx = 3;
  moved.angle = 0.01;
  for (const cv::Size size : {cv::Size(32766, 2), cv::Size(2, 32766),
                              cv::Size(32764, 3), cv::Size(1, 1), cv::Size(1, 5),
                              cv::Size(3, 1)}) {
    cv::Mat src(size, CV_8U, cv::Scalar(90)), dst(size, CV_8U);
    PreviousFrameFill fill;
    for (int i = 0; i < 3; ++i) {
      dst.setTo(0);
      fill.warp(0, src, dst, plane_warp_matrix(moved, 1.0, size, size), false);
      CHECK(cv::countNonZero(dst) == static_cast<int>(dst.total()));
    }
  }
}

TEST(shake_is_repeatable_and_has_the_asked_rms) {
  ShakeSettings s;
  s.seed = 42;
  s.translation = 10.0;
  s.rotation = 1.0;
  const ShakeGenerator a(s), b(s);
  s.seed = 43;
  const ShakeGenerator c(s);
  double sum2 = 0, differs = 0;
  const int n = 30 * 120;
  for (int i = 0; i < n; ++i) {
    const double t = i / 30.0;
    const Similarity x = a.at(t), y = b.at(t), z = c.at(t);
    CHECK(x.dx == y.dx && x.dy == y.dy && x.angle == y.angle);
    differs += std::fabs(x.dx - z.dx);
    sum2 += x.dx * x.dx;
    CHECK(std::fabs(x.dx) <= a.max_translation());
    CHECK(std::fabs(x.angle) <= a.max_angle());
  }
  CHECK_NEAR(std::sqrt(sum2 / n), 10.0, 1.5);
  CHECK(differs > 0);
}

TEST_MAIN()
