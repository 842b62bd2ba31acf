// The spring pass: a critically damped spring-damper integrated with RK4.
#include <algorithm>
#include <cmath>
#include <vector>

#include "check.h"
#include "stableflow/spring_damper.h"

using namespace stableflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Positions of one axis following `path(t)` sampled at `fps` for `seconds`.
template <typename Path>
std::vector<double> run(double k, double fps, double seconds, Path path,
                        DamperAnchor anchor) {
  SpringDamperAxis axis;
  axis.reset(path(0.0));
  std::vector<double> out{axis.position()};
  const int n = static_cast<int>(std::lround(seconds * fps));
  for (int i = 1; i <= n; ++i) {
    const double t0 = (i - 1) / fps, t1 = i / fps;
    out.push_back(axis.advance(path(t0), path(t1), t1 - t0, k, anchor));
  }
  return out;
}

}  // namespace

TEST(step_response_is_critically_damped) {
  for (DamperAnchor anchor : {DamperAnchor::kRest, DamperAnchor::kPath}) {
    // The path jumps from 0 to 10 just after t = 0 and stays there.
    auto path = [](double t) { return t > 0.0 ? 10.0 : 0.0; };
    const std::vector<double> x = run(1.9, 30, 20, path, anchor);
    const double peak = *std::max_element(x.begin(), x.end());
    if (anchor == DamperAnchor::kRest) {
      // Critical damping: it reaches the target without overshooting it.
      CHECK(peak <= 10.0 + 1e-6);
    }
    CHECK_NEAR(x.back(), 10.0, 1e-3);
    // And it never goes the wrong way.
    CHECK(*std::min_element(x.begin(), x.end()) >= -1e-9);
  }
}

TEST(step_response_matches_closed_form) {
  // For x'' + 2w x' + w^2 x = w^2 p with a unit step p, the response of a
  // critically damped system is 1 - (1 + w t) exp(-w t).
  const double k = 1.9, w = std::sqrt(k), fps = 30;
  SpringDamperAxis axis;
  axis.reset(0.0);
  double worst = 0.0;
  for (int i = 1; i <= 300; ++i) {
    const double t = i / fps;
    const double x = axis.advance(1.0, 1.0, 1.0 / fps, k, DamperAnchor::kRest);
    const double exact = 1.0 - (1.0 + w * t) * std::exp(-w * t);
    worst = std::max(worst, std::fabs(x - exact));
  }
  CHECK_LT(worst, 1e-6);
}

TEST(five_hz_jitter_attenuated_by_transfer_function) {
  // |H(jw)| of x'' + c x' + k x = k p (anchor rest) and = k p + c p'
  // (anchor path), at 5 Hz and k = 1.9.
  const double k = 1.9, c = 2 * std::sqrt(k), w = 2 * kPi * 5.0;
  const double denom = std::hypot(k - w * w, c * w);
  const double expected_rest = k / denom;
  const double expected_path = std::hypot(k, c * w) / denom;
  for (DamperAnchor anchor : {DamperAnchor::kRest, DamperAnchor::kPath}) {
    auto path = [w](double t) { return std::sin(w * t); };
    const std::vector<double> x = run(k, 60, 30, path, anchor);
    // Amplitude over the last 5 s, after the transient has died out.
    double amp = 0.0;
    for (size_t i = x.size() - 300; i < x.size(); ++i)
      amp = std::max(amp, std::fabs(x[i]));
    const double expected =
        anchor == DamperAnchor::kRest ? expected_rest : expected_path;
    CHECK_NEAR(amp, expected, 0.03 * expected);
    CHECK_LT(amp, 0.1);  // both anchors remove more than 90% at 5 Hz
  }
}

TEST(same_motion_in_seconds_same_result_at_any_frame_rate) {
  // A smooth path: 40 px at 0.3 Hz plus 5 px at 2 Hz.
  auto path = [](double t) {
    return 40 * std::sin(2 * kPi * 0.3 * t) + 5 * std::sin(2 * kPi * 2 * t);
  };
  for (DamperAnchor anchor : {DamperAnchor::kRest, DamperAnchor::kPath}) {
    const std::vector<double> a = run(1.9, 25, 10, path, anchor);
    const std::vector<double> b = run(1.9, 30, 10, path, anchor);
    const std::vector<double> c = run(1.9, 60, 10, path, anchor);
    // Compare at the times all three rates share: every 0.2 s.
    for (int i = 0; i <= 50; ++i) {
      const double xa = a[i * 5], xb = b[i * 6], xc = c[i * 12];
      CHECK_NEAR(xa, xc, 0.15);  // 0.15 px of a 45 px motion
      CHECK_NEAR(xb, xc, 0.1);
    }
  }
}

TEST(integrator_finite_and_stable_at_largest_k) {
  const double k = kMaxSpringConstant;
  for (double dt : {1e-4, 1.0 / 60, 1.0 / 5, 1.0}) {
    SpringDamperAxis axis;
    axis.reset(0.0);
    double x = 0.0;
    for (int i = 0; i < 200; ++i)
      x = axis.advance(i % 2 ? 100.0 : -100.0, i % 2 ? -100.0 : 100.0, dt, k,
                       DamperAnchor::kPath);
    CHECK(std::isfinite(x));
    CHECK(std::isfinite(axis.velocity()));
    CHECK_LT(std::fabs(x), 1000.0);
  }
  // A stiff spring follows a step within a few steps of 1/30 s.
  SpringDamperAxis axis;
  axis.reset(0.0);
  double x = 0.0;
  for (int i = 0; i < 30; ++i)
    x = axis.advance(5.0, 5.0, 1.0 / 30, k, DamperAnchor::kRest);
  CHECK_NEAR(x, 5.0, 1e-6);
}

TEST(substeps_scale_with_stiffness) {
  CHECK(SpringDamperAxis::substeps(1.0 / 30, 1.9) == 1);
  CHECK(SpringDamperAxis::substeps(1.0 / 30, 1000) >= 10);
  CHECK(SpringDamperAxis::substeps(0.0, 1.9) == 1);
}

TEST(bad_input_leaves_state_unchanged) {
  SpringDamperAxis axis;
  axis.reset(3.0);
  CHECK_NEAR(axis.advance(0.0, NAN, 0.03, 1.9, DamperAnchor::kRest), 3.0, 0);
  CHECK_NEAR(axis.advance(0.0, 1.0, -1.0, 1.9, DamperAnchor::kRest), 3.0, 0);
  CHECK(std::isfinite(axis.velocity()));
}

TEST(intent_follows_a_steady_pan_without_lag) {
  // 20 px/s from t = 1 s: once the transient has died, no steady lag (the
  // rest anchor would trail by 2 v / sqrt(k), 29 px here).
  auto path = [](double t) { return t > 1.0 ? 20.0 * (t - 1.0) : 0.0; };
  const std::vector<double> x = run(1.9, 30, 30, path, DamperAnchor::kIntent);
  CHECK_NEAR(x.back(), path(30.0), 1e-2);
}

TEST(intent_rejects_shake_like_rest_and_better_than_path) {
  // Its transfer function is (3 w^2 s + w^3) / (s + w)^3, w = sqrt(k):
  // falling as 1/f^2 like rest, where path falls only as 1/f.
  const double k = 1.9, w0 = std::sqrt(k);
  for (double hz : {1.0, 2.0, 5.0}) {
    const double w = 2 * kPi * hz;
    const double expected = std::hypot(w0 * w0 * w0, 3 * w0 * w0 * w) /
                            std::pow(w0 * w0 + w * w, 1.5);
    auto path = [w](double t) { return std::sin(w * t); };
    const std::vector<double> x = run(k, 60, 30, path, DamperAnchor::kIntent);
    const std::vector<double> p = run(k, 60, 30, path, DamperAnchor::kPath);
    double amp = 0.0, amp_path = 0.0;
    for (size_t i = x.size() - 300; i < x.size(); ++i) {
      amp = std::max(amp, std::fabs(x[i]));
      amp_path = std::max(amp_path, std::fabs(p[i]));
    }
    CHECK_NEAR(amp, expected, 0.03 * expected);
    CHECK_LT(amp, amp_path / 3);
  }
}

TEST(pull_towards_moves_the_whole_state_by_the_share_given) {
  SpringDamperAxis a, b;
  a.reset(0.0);
  b.reset(10.0);
  // Give b a velocity and a guide of its own.
  for (int i = 0; i < 5; ++i) b.advance(10.0 + i, 11.0 + i, 1 / 30.0, 1.9,
                                        DamperAnchor::kIntent);
  SpringDamperAxis unmoved = a;
  unmoved.pull_towards(b, 0.0);
  CHECK(unmoved.position() == a.position() && unmoved.velocity() == 0.0);
  SpringDamperAxis half = a;
  half.pull_towards(b, 0.5);
  CHECK_NEAR(half.position(), 0.5 * b.position(), 1e-12);
  CHECK_NEAR(half.velocity(), 0.5 * b.velocity(), 1e-12);
  SpringDamperAxis whole = a;
  whole.pull_towards(b, 1.0);
  // The same state: both go on identically.
  const double x = whole.advance(15.0, 16.0, 1 / 30.0, 1.9, DamperAnchor::kIntent);
  const double y = b.advance(15.0, 16.0, 1 / 30.0, 1.9, DamperAnchor::kIntent);
  CHECK_NEAR(x, y, 1e-12);
}

TEST_MAIN()
