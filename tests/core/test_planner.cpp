// The path planner: its quadratic programme solved exactly (against the
// dense normal equations and the optimality conditions), its crop window
// inside every frame (against the exact geometry of needed_zoom), and what
// it does to a path (a pan followed, sway removed) inside the stabilizer.
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "check.h"
#include "scripted_estimator.h"
#include "stableflow/border.h"
#include "stableflow/path_planner.h"
#include "stableflow/stabilizer.h"
#include "stableflow/warper.h"

using namespace stableflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The problem's matrix and right-hand side, written out densely from the
// objective: sum (F - P)^2 + alpha sum (second differences of past, F)^2.
void dense_problem(const AxisPlanner::Problem& p, cv::Mat& a, cv::Mat& b) {
  const int n = static_cast<int>(p.count), past = p.past_count;
  const int rows = n + past - 2;
  // D maps the extended vector (past, F) to its second differences.
  cv::Mat d = cv::Mat::zeros(std::max(rows, 0), n + past, CV_64F);
  for (int r = 0; r < rows; ++r) {
    d.at<double>(r, r) = 1.0;
    d.at<double>(r, r + 1) = -2.0;
    d.at<double>(r, r + 2) = 1.0;
  }
  cv::Mat fixed(past, 1, CV_64F);
  for (int k = 0; k < past; ++k) fixed.at<double>(k) = p.past[2 - past + k];
  const cv::Mat d_free = d.colRange(past, n + past);
  a = cv::Mat::eye(n, n, CV_64F) + p.alpha * d_free.t() * d_free;
  b = cv::Mat(n, 1, CV_64F);
  for (int i = 0; i < n; ++i) b.at<double>(i) = p.measured[i];
  if (past > 0 && rows > 0) b -= p.alpha * d_free.t() * (d.colRange(0, past) * fixed);
}

struct AxisCase {
  std::vector<double> measured, lo, hi;
  AxisPlanner::Problem problem() const {
    AxisPlanner::Problem p;
    p.measured = measured.data();
    p.lo = lo.data();
    p.hi = hi.data();
    p.count = measured.size();
    return p;
  }
};

// A shaken random walk of n frames, bounds of +-margin.
AxisCase shaken_walk(size_t n, double margin, unsigned seed) {
  std::printf("  seed %u\n", seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0.0, 2.0), shake(0.0, 6.0);
  AxisCase c;
  double walk = 0.0;
  for (size_t i = 0; i < n; ++i) {
    walk += step(rng);
    c.measured.push_back(walk + shake(rng));
    c.lo.push_back(-margin);
    c.hi.push_back(margin);
  }
  return c;
}

double max_abs_difference(const std::vector<double>& x, const cv::Mat& y) {
  double worst = 0.0;
  for (size_t i = 0; i < x.size(); ++i)
    worst = std::max(worst, std::fabs(x[i] - y.at<double>(static_cast<int>(i))));
  return worst;
}

}  // namespace

TEST(an_unbounded_plan_solves_the_normal_equations) {
  AxisCase c = shaken_walk(45, 1e6, 7);
  AxisPlanner::Problem p = c.problem();
  p.alpha = planner_alpha(0.25, 30.0);
  p.past[0] = 3.0;
  p.past[1] = 4.5;
  p.past_count = 2;
  std::vector<double> plan;
  AxisPlanner planner;
  planner.plan(p, plan);
  cv::Mat a, b, expected;
  dense_problem(p, a, b);
  cv::solve(a, b, expected, cv::DECOMP_SVD);
  CHECK_LT(max_abs_difference(plan, expected), 1e-6);
}

TEST(a_bounded_plan_meets_the_optimality_conditions) {
  // A convex programme's solution is where the gradient A x - b vanishes
  // on the free frames and pushes outwards on the bounded ones.
  for (unsigned seed : {1u, 2u, 3u}) {
    AxisCase c = shaken_walk(60, 4.0, seed);
    AxisPlanner::Problem p = c.problem();
    p.alpha = planner_alpha(0.25, 30.0);
    p.past[1] = c.measured[0];
    p.past_count = 1;
    std::vector<double> plan;
    AxisPlanner planner;
    planner.plan(p, plan);
    cv::Mat a, b;
    dense_problem(p, a, b);
    cv::Mat x(static_cast<int>(plan.size()), 1, CV_64F, plan.data());
    const cv::Mat gradient = a * x - b;
    const double tolerance = 1e-6 * cv::norm(b, cv::NORM_INF);
    int bounded = 0;
    for (size_t i = 0; i < plan.size(); ++i) {
      const double g = gradient.at<double>(static_cast<int>(i));
      const double correction = plan[i] - c.measured[i];
      CHECK_LT(correction, c.hi[i] + 1e-9);
      CHECK_LT(c.lo[i] - 1e-9, correction);
      if (correction >= c.hi[i] - 1e-9) {
        CHECK_LT(g, tolerance);
        ++bounded;
      } else if (correction <= c.lo[i] + 1e-9) {
        CHECK_LT(-tolerance, g);
        ++bounded;
      } else {
        CHECK_LT(std::fabs(g), tolerance);
      }
    }
    CHECK_LT(5, bounded);  // the bounds did matter in this case
  }
}

TEST(a_warm_start_finds_the_same_plan) {
  // Planning a frame after its neighbour (warm) or afresh (cold) must agree.
  AxisCase c = shaken_walk(80, 3.0, 11);
  AxisPlanner warm;
  std::vector<double> plan;
  for (size_t start = 0; start + 40 <= c.measured.size(); ++start) {
    AxisPlanner::Problem p = c.problem();
    p.measured += start;
    p.lo += start;
    p.hi += start;
    p.count = 40;
    p.alpha = planner_alpha(0.25, 30.0);
    warm.plan(p, plan);
    AxisPlanner cold;
    std::vector<double> fresh;
    cold.plan(p, fresh);
    double worst = 0.0;
    for (size_t i = 0; i < plan.size(); ++i)
      worst = std::max(worst, std::fabs(plan[i] - fresh[i]));
    CHECK_LT(worst, 1e-7);
  }
}

TEST(the_cutoff_halves_a_sway_at_that_frequency) {
  // Unbounded, the plan is a low-pass: a sine at the cut-off comes out at
  // half its amplitude, one at four times the cut-off nearly gone.
  const double rate = 30.0, cutoff = 0.5;
  for (double f : {cutoff, 4 * cutoff}) {
    AxisCase c;
    for (int i = 0; i < 600; ++i) {
      c.measured.push_back(10.0 * std::sin(2 * kPi * f * i / rate));
      c.lo.push_back(-1e6);
      c.hi.push_back(1e6);
    }
    AxisPlanner::Problem p = c.problem();
    p.alpha = planner_alpha(cutoff, rate);
    std::vector<double> plan;
    AxisPlanner planner;
    planner.plan(p, plan);
    double peak = 0.0;  // away from both ends
    for (int i = 200; i < 400; ++i) peak = std::max(peak, std::fabs(plan[i]));
    const double w = 2 * std::sin(kPi * f / rate);
    const double expected = 10.0 / (1.0 + p.alpha * w * w * w * w);
    CHECK_LT(std::fabs(peak - expected), 0.05);
    if (f == cutoff) CHECK_LT(std::fabs(peak - 5.0), 0.05);
  }
}

TEST(a_steady_pan_is_followed_exactly) {
  AxisCase c;
  for (int i = 0; i < 60; ++i) {
    c.measured.push_back(2.5 * i + 7.0);
    c.lo.push_back(-5.0);
    c.hi.push_back(5.0);
  }
  AxisPlanner::Problem p = c.problem();
  p.alpha = planner_alpha(0.25, 30.0);
  p.past[0] = 2.0;  // the pan, two and one frames before
  p.past[1] = 4.5;
  p.past_count = 2;
  std::vector<double> plan;
  AxisPlanner planner;
  planner.plan(p, plan);
  for (size_t i = 0; i < plan.size(); ++i)
    CHECK_LT(std::fabs(plan[i] - c.measured[i]), 1e-6);
}

TEST(the_crop_window_stays_inside_every_frame) {
  // Rotation and translation together, through the exact zoom a
  // correction needs (border.h), which knows nothing of the planner.
  std::printf("  seed 5\n");
  std::mt19937 rng(5);
  std::normal_distribution<double> px(0.0, 15.0), rad(0.0, 0.02);
  const int width = 640, height = 360;
  PathPlanner planner(width, height);
  PlannerSettings s;
  s.crop = 0.12;
  s.max_angle = 2.0 * kPi / 180.0;
  const double ceiling = PathPlanner::crop_zoom(s.crop);
  std::vector<Similarity> measured, past;
  for (int i = 0; i < 300; ++i) {
    Similarity m;
    m.dx = px(rng) + 40.0 * std::sin(i / 9.0);
    m.dy = px(rng);
    m.angle = rad(rng) + 0.03 * std::sin(i / 13.0);
    measured.push_back(m);
  }
  double worst = 1.0;
  for (size_t i = 0; i + 60 <= measured.size(); ++i) {
    const std::vector<Similarity> window(measured.begin() + i,
                                         measured.begin() + i + 60);
    const Similarity f = planner.plan(window, past, 30.0, s)[0];
    past.push_back(f);
    worst = std::max(worst, needed_zoom(f - window[0], width, height, 10.0));
  }
  std::printf("  largest zoom needed %.4f, allowed %.4f\n", worst, ceiling);
  CHECK_LT(worst, ceiling + 1e-9);
  CHECK_LT(1.0 + 0.5 * (ceiling - 1.0), worst);  // the margin was used
}

namespace {

// The output's path (measured + correction) of a 640x360 stream at 30 fps
// whose camera path is `path(t)` in x, planned over `window` frames.
std::vector<double> planned_output(double (*path)(double), int frames,
                                   int window, size_t* out_count) {
  std::vector<Similarity> motions(frames);
  for (int i = 1; i < frames; ++i)
    motions[i].dx = path(i / 30.0) - path((i - 1) / 30.0);
  StabilizerSettings s;
  s.smoother = Smoother::kPlan;
  s.window = window;
  s.border = BorderMode::kZoom;
  Stabilizer stab(640, 360, s,
                  std::make_unique<ScriptedEstimator>(std::move(motions)));
  static const cv::Mat frame(36, 64, CV_8U, cv::Scalar(0));
  std::vector<double> out;
  auto take = [&](const FrameResult& r) {
    out.push_back(r.measured_path.dx + r.correction.dx);
  };
  for (int i = 0; i < frames; ++i) {
    stab.push({frame, PixelOrder::kGray}, i / 30.0);
    if (i < (window - 1) / 2) CHECK(!stab.pop().has_value());
    while (auto r = stab.pop()) take(*r);
  }
  while (auto r = stab.pop(true)) take(*r);
  *out_count = out.size();
  return out;
}

// RMS of a path minus its centred 1 s moving average (30 fps), its first
// and last `left_out` frames left out (at least the average's half).
double high_pass_rms(const std::vector<double>& v, size_t left_out = 30) {
  double sum = 0.0;
  int count = 0;
  const size_t edge = std::max<size_t>(left_out, 15);
  for (size_t i = edge; i + edge < v.size(); ++i) {
    double mean = 0.0;
    for (size_t j = i - 15; j <= i + 15; ++j) mean += v[j];
    mean /= 31.0;
    sum += (v[i] - mean) * (v[i] - mean);
    ++count;
  }
  return std::sqrt(sum / std::max(count, 1));
}

double walking_sway(double t) { return 6.0 * std::sin(2 * kPi * 1.1 * t); }
double pan_with_sway(double t) { return 40.0 * t + walking_sway(t); }

}  // namespace

TEST(a_walking_sway_within_the_crop_is_removed) {
  // 6 px at 1.1 Hz on a 640 px frame: inside the 48 px margin of crop=0.15
  // (the planner's own default here).
  const int frames = 300;
  for (auto path : {walking_sway, pan_with_sway}) {
    size_t count = 0;
    const std::vector<double> out = planned_output(path, frames, 121, &count);
    CHECK(count == static_cast<size_t>(frames));
    std::vector<double> in;
    for (int i = 0; i < frames; ++i) in.push_back(path(i / 30.0));
    const double before = high_pass_rms(in), after = high_pass_rms(out);
    std::printf("  sway left %.4f of %.4f px\n", after, before);
    CHECK_LT(after, 0.05 * before);
  }
}

namespace {

double tripod_sway(double t) { return 5.0 * std::sin(2 * kPi * 0.4 * t); }

// The output's x path with the tripod on, planned or not.
std::vector<double> tripod_output(Smoother smoother) {
  const int frames = 200;
  std::vector<Similarity> motions(frames);
  for (int i = 1; i < frames; ++i)
    motions[i].dx = tripod_sway(i / 30.0) - tripod_sway((i - 1) / 30.0);
  StabilizerSettings s;
  s.smoother = smoother;
  s.window = 61;
  s.tripod = true;
  Stabilizer stab(640, 360, s,
                  std::make_unique<ScriptedEstimator>(std::move(motions)));
  static const cv::Mat frame(36, 64, CV_8U, cv::Scalar(0));
  std::vector<double> out;
  for (int i = 0; i < frames; ++i) {
    stab.push({frame, PixelOrder::kGray}, i / 30.0);
    while (auto r = stab.pop()) out.push_back(r->measured_path.dx + r->correction.dx);
  }
  while (auto r = stab.pop(true)) out.push_back(r->measured_path.dx + r->correction.dx);
  return out;
}

}  // namespace

TEST(the_tripod_mode_is_the_same_over_the_plan) {
  // A fixed camera is held by the tripod's spring whichever smoother is
  // chosen: the plan would follow a sway this slow.
  const std::vector<double> planned = tripod_output(Smoother::kPlan);
  const std::vector<double> physics = tripod_output(Smoother::kPhysics);
  CHECK(planned.size() == physics.size());
  double worst = 0.0;
  for (size_t i = 0; i < planned.size() && i < physics.size(); ++i)
    worst = std::max(worst, std::fabs(planned[i] - physics[i]));
  CHECK_LT(worst, 1e-9);
}

TEST(the_turn_takes_the_margin_the_shifts_leave) {
  // A pure roll of 5.2 degrees at 1 Hz on 640x360 with crop 0.2: more than
  // half the vertical margin allows a turn (4.0 degrees), less than the
  // whole.  Planned with the shifts, the turn may use all of it: the roll is
  // held, and every corner stays inside (the exact geometry of needed_zoom,
  // which knows nothing of the planner).
  const int width = 640, height = 360;
  const double crop = 0.2, kept = 1.0 - crop;
  const double half_margin_turn = 0.5 * 0.5 * height * crop / (0.5 * width * kept);
  PathPlanner planner(width, height);
  PlannerSettings s;
  s.crop = crop;
  s.max_angle = kPi / 4;
  std::vector<Similarity> measured(360);
  for (size_t i = 0; i < measured.size(); ++i)
    measured[i].angle = 0.09 * std::sin(2 * kPi * 1.0 * i / 30.0);
  std::vector<Similarity> past;
  std::vector<double> in, out;
  double largest_turn = 0.0, worst_zoom = 1.0;
  for (size_t i = 0; i + 61 <= measured.size(); ++i) {
    const std::vector<Similarity> window(measured.begin() + i,
                                         measured.begin() + i + 61);
    const Similarity f = planner.plan(window, past, 30.0, s)[0];
    past.push_back(f);
    const Similarity c = f - window[0];
    largest_turn = std::max(largest_turn, std::fabs(c.angle));
    worst_zoom = std::max(worst_zoom, needed_zoom(c, width, height, 10.0));
    in.push_back(window[0].angle);
    out.push_back(f.angle);
  }
  std::printf("  largest turn %.2f degrees (half the margin: %.2f), zoom needed "
              "%.4f of %.4f, roll left %.4f of %.4f rad\n",
              largest_turn * 180 / kPi, half_margin_turn * 180 / kPi, worst_zoom,
              PathPlanner::crop_zoom(crop), high_pass_rms(out), high_pass_rms(in));
  CHECK_LT(worst_zoom, PathPlanner::crop_zoom(crop) + 1e-9);
  CHECK_LT(1.2 * half_margin_turn, largest_turn);
  CHECK_LT(high_pass_rms(out), 0.1 * high_pass_rms(in));
}

TEST(the_window_zooms_into_a_stretch_of_shake_and_keeps_the_frame_elsewhere) {
  // 4 s calm (0.5 px), 3 s of 25 px sway at 1.5 Hz, 4 s calm, planned 2 s
  // ahead with border=zoom: no frame shows a border (needed_zoom), the
  // zoom is at most the crop's, rises before the sway comes, keeps nearly
  // the whole frame where it is calm and does not follow the sway.
  const int frames = 330, width = 640, height = 360;
  auto camera = [](int i) {
    const double t = i / 30.0;
    const double a = (t >= 4.0 && t < 7.0) ? 25.0 : 0.5;
    return a * std::sin(2 * kPi * 1.5 * t);
  };
  std::vector<Similarity> motions(frames);
  for (int i = 1; i < frames; ++i) motions[i].dx = camera(i) - camera(i - 1);
  StabilizerSettings s;
  s.smoother = Smoother::kPlan;
  s.window = 121;
  s.border = BorderMode::kZoom;
  Stabilizer stab(width, height, s,
                  std::make_unique<ScriptedEstimator>(std::move(motions)));
  static const cv::Mat frame(36, 64, CV_8U, cv::Scalar(0));
  std::vector<FrameResult> out;
  for (int i = 0; i < frames; ++i) {
    stab.push({frame, PixelOrder::kGray}, i / 30.0);
    while (auto r = stab.pop()) out.push_back(*r);
  }
  while (auto r = stab.pop(true)) out.push_back(*r);
  CHECK(out.size() == static_cast<size_t>(frames));
  const double ceiling = PathPlanner::crop_zoom(s.crop);
  double worst_step = 0.0, calm_zoom = 1.0;
  std::vector<double> sway_zoom, sway_need;
  for (size_t i = 0; i < out.size(); ++i) {
    const double z = out[i].zoom;
    const double need = needed_zoom(out[i].correction, width, height, ceiling);
    CHECK(z >= need - 1e-9);
    CHECK_LT(z, ceiling + 1e-9);
    if (i > 0) worst_step = std::max(worst_step, std::fabs(z - out[i - 1].zoom));
    if (i >= 30 && i < 60) calm_zoom = std::max(calm_zoom, z);
    if (i >= 120 && i < 210) {
      sway_zoom.push_back(100.0 * std::log(z));
      sway_need.push_back(100.0 * std::log(need));
    }
  }
  const double at_sway = out[120].zoom, before = out[105].zoom;
  // The breathing measure, RMS about the 1 s moving average (% of the
  // zoom), sees what each frame's correction alone would ask for.
  const double breathing = high_pass_rms(sway_zoom, 15);
  const double needs_breathing = high_pass_rms(sway_need, 15);
  std::printf("  zoom: calm %.4f, 0.5 s before the sway %.4f, as it starts %.4f, "
              "largest step %.5f, breathing in the sway %.4f%% (the needs' %.4f%%)\n",
              calm_zoom, before, at_sway, worst_step, breathing, needs_breathing);
  CHECK_LT(calm_zoom, 1.02);
  CHECK_LT(1.0 + 0.5 * (at_sway - 1.0), before);  // rising ahead of the sway
  CHECK_LT(1.05, at_sway);
  CHECK_LT(worst_step, 0.005);
  CHECK_LT(0.5, needs_breathing);
  CHECK_LT(breathing, 0.05);
}

TEST(a_large_frame_with_a_small_crop_is_solved_every_frame) {
  // At 1920x1080 the turn's weight is about 4e5 and the corner rows' Schur
  // entries fall to 1e-11: the solver must judge dependence relative to
  // them, not to 1.  8 degrees of roll and 80 px of shake at crops of
  // 0.1, 0.05 and 0.02: every frame solved, every corner inside.
  const int width = 1920, height = 1080;
  std::mt19937 rng(3);
  std::normal_distribution<double> px(0.0, 40.0), rad(0.0, 0.03);
  std::vector<Similarity> measured(200);
  for (size_t i = 0; i < measured.size(); ++i) {
    measured[i].dx = px(rng) + 80.0 * std::sin(i / 7.0);
    measured[i].dy = px(rng);
    measured[i].angle = rad(rng) + 0.14 * std::sin(i / 11.0);
  }
  for (double crop : {0.1, 0.05, 0.02}) {
    PathPlanner planner(width, height);
    PlannerSettings s;
    s.crop = crop;
    s.max_angle = kPi / 4;
    std::vector<Similarity> past;
    int unsolved = 0;
    double worst = 1.0;
    for (size_t i = 0; i + 61 <= measured.size(); ++i) {
      const std::vector<Similarity> window(measured.begin() + i,
                                           measured.begin() + i + 61);
      const Similarity f = planner.plan(window, past, 30.0, s)[0];
      unsolved += planner.solved() ? 0 : 1;
      past.push_back(f);
      worst = std::max(worst, needed_zoom(f - window[0], width, height, 10.0));
    }
    std::printf("  crop %.2f: %d plans not solved, zoom needed %.4f of %.4f\n",
                crop, unsolved, worst, PathPlanner::crop_zoom(crop));
    CHECK(unsolved == 0);
    CHECK_LT(worst, PathPlanner::crop_zoom(crop) + 1e-9);
  }
}

namespace {

// How far (px) the output's farthest corner falls outside the input frame,
// by the renderer's own map (warper.h) at the window's zoom, not the
// planner's geometry.
double rendered_corner_overflow(const Similarity& correction, double kept,
                                int width, int height) {
  const cv::Size size(width, height);
  const cv::Matx23d forward =
      plane_warp_matrix(correction, 1.0 / kept, size, size);
  cv::Matx33d f(forward(0, 0), forward(0, 1), forward(0, 2), forward(1, 0),
                forward(1, 1), forward(1, 2), 0.0, 0.0, 1.0);
  const cv::Matx33d back = f.inv();
  double worst = -1e300;
  for (double x : {0.0, double(width)}) {
    for (double y : {0.0, double(height)}) {
      const cv::Vec3d p = back * cv::Vec3d(x, y, 1.0);
      worst = std::max({worst, -p[0], p[0] - width, -p[1], p[1] - height});
    }
  }
  return worst;
}

struct RollPlan {
  double roll_left = 0.0;       // high-pass RMS of the output's angle, rad
  double worst_overflow = 0.0;  // px, by the renderer's map
  int frames_outside = 0;       // frames with a corner > 1 px outside
  int calm_frames_outside = 0;  // of them, frames 2 s or more from the roll
  int unsolved = 0;             // plans the solver did not finish
};

// A 640x360 camera calm (0.6 degrees of roll at 1 Hz) but for 2 s of a
// 10-degree roll at 1 Hz, which the window of crop 0.2 cannot hold alone,
// planned 2 s ahead with a fill allowance of `allowance`.
RollPlan plan_roll_spikes(double allowance) {
  const int width = 640, height = 360, frames = 360;
  const double crop = 0.2;
  PathPlanner planner(width, height);
  PlannerSettings s;
  s.crop = crop;
  s.max_angle = kPi / 4;
  s.fill_allowance = allowance;
  std::vector<Similarity> measured(frames);
  for (int i = 0; i < frames; ++i) {
    const double t = i / 30.0;
    const double amplitude = (t >= 5.0 && t < 7.0) ? 0.175 : 0.01;
    measured[i].angle = amplitude * std::sin(2 * kPi * 1.0 * t);
  }
  RollPlan r;
  std::vector<Similarity> past;
  std::vector<double> out;
  for (int i = 0; i + 61 <= frames; ++i) {
    const std::vector<Similarity> window(measured.begin() + i,
                                         measured.begin() + i + 61);
    const Similarity f = planner.plan(window, past, 30.0, s)[0];
    r.unsolved += planner.solved() ? 0 : 1;
    past.push_back(f);
    out.push_back(f.angle);
    const double over =
        rendered_corner_overflow(f - window[0], 1.0 - crop, width, height);
    r.worst_overflow = std::max(r.worst_overflow, over);
    if (over > 1.0) {
      ++r.frames_outside;
      const double t = i / 30.0;
      if (t < 3.0 || t >= 9.0) ++r.calm_frames_outside;
    }
  }
  r.roll_left = high_pass_rms(out);
  return r;
}

}  // namespace

TEST(a_fill_allowance_is_spent_on_the_roll_it_pays_for) {
  // Without an allowance no corner leaves the frame; with 1% of the width
  // (6.4 px) the corners leave it by at most that, only around the big
  // roll, and the roll left is smaller.  Corners by the renderer's map.
  const RollPlan none = plan_roll_spikes(0.0);
  const RollPlan some = plan_roll_spikes(0.01);
  const double allowance_px = 0.01 * 640;
  std::printf("  roll left %.5f rad without an allowance, %.5f with; corners out "
              "by %.2f / %.2f px, on %d / %d frames (%d / %d calm); %d / %d "
              "plans not solved\n",
              none.roll_left, some.roll_left, none.worst_overflow,
              some.worst_overflow, none.frames_outside, some.frames_outside,
              none.calm_frames_outside, some.calm_frames_outside, none.unsolved,
              some.unsolved);
  CHECK(none.unsolved == 0 && some.unsolved == 0);
  CHECK(none.frames_outside == 0);
  CHECK_LT(none.worst_overflow, 0.5);
  CHECK_LT(0, some.frames_outside);
  CHECK_LT(some.worst_overflow, allowance_px + 0.5);
  CHECK(some.calm_frames_outside == 0);
  CHECK_LT(some.roll_left, 0.9 * none.roll_left);
}

TEST_MAIN()
