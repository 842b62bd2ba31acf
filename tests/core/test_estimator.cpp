// Motion estimation on a textured image moved by a known similarity.
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "check.h"
#include "stableflow/area_resize.h"
#include "stableflow/corner_search.h"
#include "stableflow/denoise.h"
#include "stableflow/motion_estimator.h"
#include "stableflow/noise.h"
#include "stableflow/synthetic_scene.h"

using namespace stableflow;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

MotionEstimate estimate_between(const Similarity& a, const Similarity& b,
                                MotionModel model) {
  const cv::Mat scene = make_texture(cv::Size(900, 700), 7);
  cv::Mat f0, f1;
  render_view(scene, a, cv::Size(640, 360), f0);
  render_view(scene, b, cv::Size(640, 360), f1);
  LkEstimatorSettings s;
  s.model = model;
  LkMotionEstimator estimator(s);
  const MotionEstimate first = estimator.estimate(f0);
  CHECK(!first.valid);  // nothing to compare the first frame with
  return estimator.estimate(f1);
}

// A track's start anywhere in a 480x270 analysis image, and a tracking
// error with the given deviation per axis. Each draws y before x, the order
// the tests' data were first drawn in, so that their margins stay as
// measured.
cv::Point2f random_point(cv::RNG& rng) {
  const float y = rng.uniform(0.f, 270.f);
  return {rng.uniform(0.f, 480.f), y};
}

cv::Point2f tracking_error(cv::RNG& rng, double sigma) {
  const float y = static_cast<float>(rng.gaussian(sigma));
  return {static_cast<float>(rng.gaussian(sigma)), y};
}

}  // namespace

TEST(recovers_a_known_shift) {
  Similarity b;
  b.dx = 7.3;
  b.dy = -4.6;
  const MotionEstimate e = estimate_between({}, b, MotionModel::kRigid);
  CHECK(e.valid);
  CHECK_NEAR(e.motion.dx, 7.3, 0.2);
  CHECK_NEAR(e.motion.dy, -4.6, 0.2);
  CHECK_NEAR(e.motion.angle / kDeg, 0.0, 0.05);
  CHECK(e.inliers >= 50);
}

TEST(recovers_a_known_rotation_and_shift) {
  Similarity b;
  b.dx = -3.1;
  b.dy = 2.2;
  b.angle = 1.2 * kDeg;
  const MotionEstimate e = estimate_between({}, b, MotionModel::kRigid);
  CHECK(e.valid);
  CHECK_NEAR(e.motion.dx, -3.1, 0.2);
  CHECK_NEAR(e.motion.dy, 2.2, 0.2);
  CHECK_NEAR(e.motion.angle / kDeg, 1.2, 0.05);
  CHECK_NEAR(e.motion.log_scale, 0.0, 0.0);  // rigid: no scale
}

TEST(similarity_model_recovers_scale) {
  Similarity b;
  b.log_scale = std::log(1.02);
  b.dx = 1.0;
  const MotionEstimate e = estimate_between({}, b, MotionModel::kSimilarity);
  CHECK(e.valid);
  CHECK_NEAR(std::exp(e.motion.log_scale), 1.02, 0.002);
  CHECK_NEAR(e.motion.dx, 1.0, 0.2);
}

TEST(translation_model_ignores_rotation) {
  Similarity b;
  b.dx = 5.0;
  const MotionEstimate e = estimate_between({}, b, MotionModel::kTranslation);
  CHECK(e.valid);
  CHECK_NEAR(e.motion.dx, 5.0, 0.2);
  CHECK_NEAR(e.motion.angle, 0.0, 0.0);
}

// A still background with a slow object across a third of the corners: any
// model between the two motions is within a loose threshold of both groups,
// so a loose fit averages them. The fit must keep to the larger group.
TEST(a_slow_object_does_not_pull_the_background_motion) {
  const cv::Size size(480, 270);
  cv::RNG rng(5);
  std::vector<cv::Point2f> from, to, background_from, background_to;
  for (int i = 0; i < 150; ++i) {
    const bool on_object = i % 3 == 0;
    const cv::Point2f p = random_point(rng);
    const cv::Point2f q = p + tracking_error(rng, 0.1) +
                          (on_object ? cv::Point2f(1.2f, 0.3f) : cv::Point2f());
    from.push_back(p);
    to.push_back(q);
    if (!on_object) {
      background_from.push_back(p);
      background_to.push_back(q);
    }
  }
  LkEstimatorSettings s;
  std::vector<unsigned char> inliers;
  const MotionEstimate e = fit_similarity(from, to, size, MotionModel::kRigid,
                                          s.ransac_threshold, s.min_inliers,
                                          &inliers);
  // What the background alone gives (its tracking noise included).
  const MotionEstimate b =
      fit_similarity(background_from, background_to, size, MotionModel::kRigid,
                     s.ransac_threshold, s.min_inliers, nullptr);
  CHECK(e.valid && b.valid);
  std::printf("  dx %.4f dy %.4f angle %.4f deg, %d inliers; background "
              "alone %.4f %.4f %.4f\n", e.motion.dx, e.motion.dy,
              e.motion.angle / kDeg, e.inliers, b.motion.dx, b.motion.dy,
              b.motion.angle / kDeg);
  CHECK_NEAR(e.motion.dx, b.motion.dx, 0.01);
  CHECK_NEAR(e.motion.dy, b.motion.dy, 0.01);
  CHECK_NEAR(e.motion.angle / kDeg, b.motion.angle / kDeg, 0.002);
  int object_inliers = 0;
  for (size_t i = 0; i < inliers.size(); i += 3) object_inliers += inliers[i] != 0;
  CHECK(object_inliers <= 5);
}

// Tracks spread wider than the tight threshold (heavy noise, blur): the
// loose fit still gives the motion rather than none.
TEST(noisy_tracks_fall_back_to_the_loose_threshold) {
  // Each track is off the true motion by exactly 1 px, in one of four
  // directions: the tight fit finds no model within 0.6 px of 10 of them;
  // at 1.5 px the true one is within reach of all 32 (RANSAC's two-point
  // models are off it by up to a pixel, so it keeps fewer).
  const cv::Size size(480, 270);
  const cv::Point2f motion(2.0f, -1.0f);
  const cv::Point2f errors[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  cv::RNG rng(9);
  std::vector<cv::Point2f> from, to;
  for (int i = 0; i < 32; ++i) {
    const cv::Point2f p = random_point(rng);
    from.push_back(p);
    to.push_back(p + motion + errors[i % 4]);
  }
  LkEstimatorSettings s;
  const MotionEstimate tight = fit_similarity(
      from, to, size, s.model, s.ransac_threshold, s.min_inliers, nullptr);
  const MotionEstimate e = fit_motion(from, to, size, s, nullptr);
  std::printf("  tight: %d inliers; fallback: %d inliers, dx %.3f dy %.3f\n",
              tight.inliers, e.inliers, e.motion.dx, e.motion.dy);
  CHECK(!tight.valid);
  CHECK(e.valid);
  CHECK_NEAR(e.motion.dx, 2.0, 0.4);
  CHECK_NEAR(e.motion.dy, -1.0, 0.4);
}

// A crisp object in front of a background whose tracks are spread by blur
// or noise: the tight fit keeps the object (its tracks agree to a tenth of
// a pixel), under a third of all; the loose fit keeps the background.
TEST(a_crisp_object_does_not_win_over_a_noisy_background) {
  const cv::Size size(480, 270);
  cv::RNG rng(11);
  std::vector<cv::Point2f> from, to;
  for (int i = 0; i < 190; ++i) {
    const bool on_object = i < 40;
    const cv::Point2f p = random_point(rng);
    const cv::Point2f noise = tracking_error(rng, on_object ? 0.05 : 0.9);
    from.push_back(p);
    to.push_back(p + noise + (on_object ? cv::Point2f(3.0f, 0.0f)
                                        : cv::Point2f()));
  }
  LkEstimatorSettings s;
  const MotionEstimate e = fit_motion(from, to, size, s, nullptr);
  std::printf("  dx %.3f dy %.3f, %d of %d inliers\n", e.motion.dx,
              e.motion.dy, e.inliers, e.features);
  CHECK(e.valid);
  // The background's 150 noisy tracks leave a few tenths of a pixel; the
  // object is 3 px away.
  CHECK_NEAR(e.motion.dx, 0.0, 0.5);
  CHECK_NEAR(e.motion.dy, 0.0, 0.5);
}

TEST(featureless_and_noise_frames_give_unknown_motion) {
  LkMotionEstimator estimator;
  const cv::Mat flat(360, 640, CV_8U, cv::Scalar(90));
  estimator.estimate(flat);
  CHECK(!estimator.estimate(flat).valid);

  // Independent noise in each frame: nothing consistent to track.
  cv::Mat n0(360, 640, CV_8U), n1(360, 640, CV_8U);
  cv::RNG rng(3);
  rng.fill(n0, cv::RNG::UNIFORM, 0, 256);
  rng.fill(n1, cv::RNG::UNIFORM, 0, 256);
  LkMotionEstimator e2;
  e2.estimate(n0);
  const MotionEstimate e = e2.estimate(n1);
  CHECK(!e.valid || (std::fabs(e.motion.dx) < 3 && std::fabs(e.motion.dy) < 3));
}

TEST(tiny_and_changing_sizes_do_not_crash) {
  LkMotionEstimator estimator;
  for (int s : {1, 4, 8, 16, 33}) {
    cv::Mat m(s, s, CV_8U, cv::Scalar(10));
    estimator.estimate(m);
    CHECK(!estimator.estimate(m).valid);
  }
  CHECK(!estimator.estimate(cv::Mat()).valid);
}

TEST(analysis_image_is_downscaled_and_gray) {
  cv::Mat rgb(720, 1280, CV_8UC3, cv::Scalar(10, 20, 30)), gray;
  AnalysisScratch scratch;
  const double f = make_analysis_image(rgb, PixelOrder::kRGB, 480, scratch, gray);
  CHECK_NEAR(f, 1280.0 / 480.0, 1e-12);
  CHECK(gray.cols == 480 && gray.rows == 270 && gray.channels() == 1);
  cv::Mat small(100, 120, CV_8UC1, cv::Scalar(5));
  CHECK_NEAR(make_analysis_image(small, PixelOrder::kGray, 480, scratch, gray),
             1.0, 0);
  CHECK(gray.cols == 120);
}

// A colour frame under twice the analysis width is made gray first and then
// shrunk; the oracle is OpenCV's conversion followed by INTER_AREA, and the
// gray image of a frame must not depend on how its channels are packed.
TEST(a_small_colour_frame_gives_the_gray_analysis_image) {
  const cv::Mat texture = make_texture(cv::Size(640, 360), 9);
  cv::Mat bgr;
  cv::Mat channels[] = {texture, 255 - texture, texture / 2 + 60};
  cv::merge(channels, 3, bgr);
  cv::Mat expected_gray, expected;
  cv::cvtColor(bgr, expected_gray, cv::COLOR_BGR2GRAY);
  cv::resize(expected_gray, expected, cv::Size(480, 270), 0, 0, cv::INTER_AREA);
  const std::pair<PixelOrder, int> packings[] = {
      {PixelOrder::kBGR, -1}, {PixelOrder::kRGB, cv::COLOR_BGR2RGB},
      {PixelOrder::kBGRA, cv::COLOR_BGR2BGRA}, {PixelOrder::kRGBA, cv::COLOR_BGR2RGBA}};
  for (const auto& [order, conversion] : packings) {
    cv::Mat frame, gray;  // not a header of bgr: a conversion would write into it
    if (conversion >= 0) cv::cvtColor(bgr, frame, conversion);
    else frame = bgr;
    AnalysisScratch scratch;
    const double f = make_analysis_image(frame, order, 480, scratch, gray);
    CHECK_NEAR(f, 640.0 / 480.0, 1e-12);
    CHECK(gray.size() == expected.size() && gray.type() == CV_8UC1);
    if (gray.size() == expected.size())
      CHECK(cv::norm(gray, expected, cv::NORM_INF) <= 1.0);
  }
}

// The analysis image is made by halvings and a last bilinear step; whatever
// the frame size (odd ones drop a column or row), a shift measured on it and
// scaled by the returned factor must be the shift in frame pixels: within a
// tenth of an analysis pixel (2% of the shift), where the tracker's own bias
// on this texture is under 1% and a wrong factor would be off by far more.
TEST(analysis_image_keeps_the_frame_geometry) {
  const cv::Mat scene = make_texture(cv::Size(2400, 1500), 11);
  for (const cv::Size size : {cv::Size(640, 360), cv::Size(1280, 720),
                              cv::Size(1281, 721), cv::Size(1920, 1080)}) {
    Similarity b;
    b.dx = 0.011 * size.width;  // about 5 analysis pixels at any size
    b.dy = -0.007 * size.width;
    cv::Mat f0, f1, gray;
    render_view(scene, {}, size, f0);
    render_view(scene, b, size, f1);
    AnalysisScratch scratch;
    LkMotionEstimator estimator;
    double factor = make_analysis_image(f0, PixelOrder::kGray, 480, scratch, gray);
    estimator.estimate(gray);
    factor = make_analysis_image(f1, PixelOrder::kGray, 480, scratch, gray);
    CHECK(gray.cols == 480);
    const MotionEstimate e = estimator.estimate(gray);
    CHECK(e.valid);
    CHECK_NEAR(e.motion.dx * factor, b.dx, 0.1 * factor);
    CHECK_NEAR(e.motion.dy * factor, b.dy, 0.1 * factor);
  }
}

// The oracle is OpenCV's INTER_AREA itself: the same footprint averages,
// so every pixel within one level of it and no bias, on noise, a texture
// and hard edges (a checkerboard whose squares do not fall on the grid).
TEST(area_shrinker_averages_as_inter_area) {
  cv::RNG rng(5);
  AreaShrinker shrinker;
  const std::pair<cv::Size, cv::Size> cases[] = {
      {{640, 360}, {480, 270}}, {{634, 360}, {480, 272}},
      {{498, 298}, {480, 287}}, {{959, 539}, {480, 270}},
      {{720, 576}, {480, 384}}, {{481, 271}, {480, 270}},
      {{100, 60}, {99, 59}},    {{480, 270}, {480, 270}}};
  for (const auto& [from, to] : cases) {
    cv::Mat noise(from, CV_8UC1), board(from, CV_8UC1);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    for (int y = 0; y < from.height; ++y)
      for (int x = 0; x < from.width; ++x)
        board.at<uchar>(y, x) = ((x / 7 + y / 5) % 2) ? 250 : 5;
    const cv::Mat texture = make_texture(from, 3);
    for (const cv::Mat& src : {noise, board, texture}) {
      CHECK(AreaShrinker::handles(src, to));
      cv::Mat ours, theirs, diff;
      shrinker.shrink(src, ours, to);
      cv::resize(src, theirs, to, 0, 0, cv::INTER_AREA);
      CHECK(ours.size() == to && ours.type() == CV_8UC1);
      cv::absdiff(ours, theirs, diff);
      double worst = 0;
      cv::minMaxLoc(diff, nullptr, &worst);
      CHECK(worst <= 1.0);
      cv::Mat signed_diff;
      cv::subtract(ours, theirs, signed_diff, cv::noArray(), CV_32F);
      CHECK_NEAR(cv::mean(signed_diff)[0], 0.0, 0.02);
    }
  }
  // Not for colour, nor for a factor of 2 or more (the halvings' case).
  CHECK(!AreaShrinker::handles(cv::Mat(360, 640, CV_8UC3), {480, 270}));
  CHECK(!AreaShrinker::handles(cv::Mat(360, 960, CV_8UC1), {480, 180}));
  CHECK(!AreaShrinker::handles(cv::Mat(270, 480, CV_8UC1), {481, 270}));
  CHECK(!AreaShrinker::handles(cv::Mat(2, 480, CV_8UC1), {479, 2}));
  // The smallest it takes, read to its last pixel.
  cv::Mat three(3, 5, CV_8UC1), ours, theirs;
  rng.fill(three, cv::RNG::UNIFORM, 0, 256);
  CHECK(AreaShrinker::handles(three, {4, 2}));
  shrinker.shrink(three, ours, {4, 2});
  cv::resize(three, theirs, {4, 2}, 0, 0, cv::INTER_AREA);
  CHECK(cv::norm(ours, theirs, cv::NORM_INF) <= 1.0);
}

TEST(median_denoising_recovers_motion_under_salt_and_pepper) {
  const cv::Mat scene = make_texture(cv::Size(900, 700), 7);
  Similarity b;
  b.dx = 4.2;
  b.dy = -2.5;
  cv::Mat f0, f1;
  render_view(scene, {}, cv::Size(640, 360), f0);
  render_view(scene, b, cv::Size(640, 360), f1);
  NoiseSettings noise;
  noise.salt_pepper = 0.2;
  add_noise(f0, noise, 1);
  add_noise(f1, noise, 2);
  int inliers[2];
  for (Denoiser d : {Denoiser::kNone, Denoiser::kMedian}) {
    LkMotionEstimator estimator;
    cv::Mat c0, c1;
    denoise_analysis(f0, c0, d);
    denoise_analysis(f1, c1, d);
    estimator.estimate(c0);
    const MotionEstimate e = estimator.estimate(c1);
    inliers[d == Denoiser::kMedian] = e.inliers;
    if (d == Denoiser::kMedian) {
      CHECK(e.valid);
      CHECK_NEAR(e.motion.dx, 4.2, 0.3);
      CHECK_NEAR(e.motion.dy, -2.5, 0.3);
    }
  }
  std::printf("  inliers without denoising %d, with median %d\n", inliers[0],
              inliers[1]);
  CHECK_LT(inliers[0], inliers[1]);
}

TEST(noise_sigma_is_estimated) {
  const cv::Mat clean = make_texture(cv::Size(480, 270), 3);
  CHECK_LT(estimate_noise_sigma(clean), 3.0);
  for (double sigma : {10.0, 30.0}) {
    cv::Mat noisy = clean.clone();
    NoiseSettings n;
    n.awgn_sigma = sigma;
    add_noise(noisy, n, 9);
    CHECK_NEAR(estimate_noise_sigma(noisy), sigma, 0.2 * sigma);
  }
}

TEST(every_denoiser_keeps_size_and_type) {
  cv::Mat in(90, 160, CV_8U), out;
  cv::RNG(5).fill(in, cv::RNG::UNIFORM, 0, 256);
  for (Denoiser d : {Denoiser::kNone, Denoiser::kMedian, Denoiser::kGaussian,
                     Denoiser::kBilateral, Denoiser::kNlMeans}) {
    denoise_analysis(in, out, d);
    CHECK(out.size() == in.size() && out.type() == in.type());
  }
}

// With no denoising the output is a header over the input's pixels, which
// in the element are a video frame's, unmapped and recycled after the call.
// A later call with a filter must not write into them.
TEST(a_denoiser_never_writes_into_a_previous_input) {
  for (Denoiser d : {Denoiser::kMedian, Denoiser::kGaussian,
                     Denoiser::kBilateral, Denoiser::kNlMeans}) {
    std::vector<unsigned char> first_pixels(90 * 160, 7);
    cv::Mat first(90, 160, CV_8U, first_pixels.data());  // not owned
    cv::Mat second(90, 160, CV_8U), out;
    cv::RNG(3).fill(second, cv::RNG::UNIFORM, 0, 256);
    denoise_analysis(first, out, Denoiser::kNone);
    denoise_analysis(second, out, d);
    CHECK(out.data != first_pixels.data());
    CHECK(cv::countNonZero(first != 7) == 0);
  }
}

// The kept-buffer search must pick OpenCV's corners, in OpenCV's order: on
// a texture, under a mask with holes, and on a picture of flat areas whose
// measures tie; and on a rect of its measure as on a copy of that rect.
TEST(corner_search_finds_the_corners_of_good_features_to_track) {
  cv::Mat texture = make_texture(cv::Size(480, 270), 11), bars(270, 480, CV_8U);
  for (int x = 0; x < bars.cols; ++x)
    bars.col(x).setTo(cv::Scalar(40 * ((x / 60) % 5)));
  cv::rectangle(bars, cv::Rect(100, 90, 200, 60), cv::Scalar(220), -1);
  cv::Mat mask(270, 480, CV_8U, cv::Scalar(255));
  cv::circle(mask, cv::Point(240, 135), 60, cv::Scalar(0), -1);
  cv::circle(mask, cv::Point(60, 200), 30, cv::Scalar(0), -1);
  CornerSearch search;
  std::vector<cv::Point2f> ours, theirs;
  for (const cv::Mat* image : {&texture, &bars}) {
    const cv::Mat& measure = search.measure(*image);
    search.find(measure, cv::Mat(), 150, 0.01, 6.75, ours);
    cv::goodFeaturesToTrack(*image, theirs, 150, 0.01, 6.75);
    CHECK(!ours.empty());
    CHECK(ours == theirs);
    search.find(measure, mask, 80, 0.01, 6.75, ours);
    cv::goodFeaturesToTrack(*image, theirs, 80, 0.01, 6.75, mask);
    CHECK(ours == theirs);
    // A rect of the measure: the corners of the same values copied out,
    // in the rect's own pixels.
    const cv::Rect cell(120, 67, 120, 68);
    search.find(measure(cell).clone(), mask(cell).clone(), 20, 0.05, 6.75,
                theirs);
    search.find(measure(cell), mask(cell), 20, 0.05, 6.75, ours);
    CHECK(!ours.empty());
    CHECK(ours == theirs);
  }
}

TEST_MAIN()

namespace {

// Tracks of a background that does not move (tracking noise 0.1 px) spread
// over the whole 480x270 image but the band x in [160, 320), and of an
// object inside that band moving by object_motion: `object` tracks against
// `background` ones.
void background_and_object(int background, int object,
                           const cv::Point2f& object_motion, cv::RNG& rng,
                           std::vector<cv::Point2f>& from,
                           std::vector<cv::Point2f>& to) {
  for (int i = 0; i < background + object; ++i) {
    const bool on_object = i >= background;
    cv::Point2f p = random_point(rng);
    if (on_object) p.x = 160.f + std::fmod(p.x, 160.f);
    else if (p.x >= 160.f && p.x < 320.f) p.x = p.x < 240.f ? p.x - 160.f : p.x + 160.f;
    from.push_back(p);
    to.push_back(p + tracking_error(rng, 0.1) +
                 (on_object ? object_motion : cv::Point2f()));
  }
}

// 45 background tracks against 110 on an object moving by (4, -2) px.
void denser_object(std::vector<cv::Point2f>& from, std::vector<cv::Point2f>& to) {
  cv::RNG rng(21);
  background_and_object(45, 110, cv::Point2f(4.0f, -2.0f), rng, from, to);
}

}  // namespace

TEST(corner_grid_cells_partition_the_image) {
  for (const cv::Size size : {cv::Size(480, 270), cv::Size(481, 271), cv::Size(7, 5)}) {
    const CornerGrid grid(size);
    int area = 0;
    for (int c = 0; c < grid.cells(); ++c) {
      const cv::Rect r = grid.rect(c);
      area += r.area();
      for (int y = r.y; y < r.y + r.height; ++y)
        for (int x = r.x; x < r.x + r.width; ++x)
          if (grid.cell_of(cv::Point2f(x + 0.5f, y + 0.5f)) != c) {
            CHECK(false);
            return;
          }
    }
    CHECK(area == size.area());
  }
}

// The largest group is the camera, as it measured better on handheld
// footage (a fixed camera has an estimator of its own): 110 tracks on an
// object moving by (4, -2) px beside 45 still ones give the object's motion.
TEST(a_handheld_camera_takes_the_largest_group) {
  const cv::Size size(480, 270);
  std::vector<cv::Point2f> from, to;
  denser_object(from, to);
  LkEstimatorSettings s;
  const MotionEstimate e = fit_motion(from, to, size, s, nullptr);
  CHECK(e.valid);
  CHECK_NEAR(e.motion.dx, 4.0, 0.1);
  CHECK_NEAR(e.motion.dy, -2.0, 0.1);
}
