// The Gaussian pass: centred, renormalised where the window is cut.
#include "check.h"
#include "stableflow/gaussian_window.h"

using namespace stableflow;

namespace {

std::deque<Similarity> linear_path(int n, double slope, double offset) {
  std::deque<Similarity> p;
  for (int i = 0; i < n; ++i) {
    Similarity s;
    s.dx = offset + slope * i;
    s.dy = -2 * offset + 0.5 * slope * i;
    s.angle = 0.001 * i;
    p.push_back(s);
  }
  return p;
}

}  // namespace

TEST(weights_are_symmetric_and_peak_in_the_middle) {
  const std::vector<double> w = gaussian_weights(7, 4.0);
  CHECK(w.size() == 15);
  for (int j = 0; j < 7; ++j) {
    CHECK_NEAR(w[j], w[14 - j], 1e-15);
    CHECK_LT(w[j], w[j + 1]);
  }
  CHECK(gaussian_weights(0, 4.0).size() == 1);
}

TEST(constant_path_is_preserved_everywhere) {
  const std::deque<Similarity> p = linear_path(20, 0.0, 7.0);
  const std::vector<double> w = gaussian_weights(7, 4.0);
  for (size_t i = 0; i < p.size(); ++i) {  // including the cut ends
    const Similarity s = gaussian_smooth_at(p, i, w);
    CHECK_NEAR(s.dx, 7.0, 1e-12);
    CHECK_NEAR(s.dy, -14.0, 1e-12);
  }
}

TEST(linear_path_is_preserved_inside_the_stream) {
  const std::deque<Similarity> p = linear_path(40, 1.7, -3.0);
  for (double sigma : {0.5, 2.0, 4.0, 50.0}) {
    const std::vector<double> w = gaussian_weights(7, sigma);
    for (size_t i = 7; i + 7 < p.size(); ++i) {
      const Similarity s = gaussian_smooth_at(p, i, w);
      CHECK_NEAR(s.dx, p[i].dx, 1e-9);
      CHECK_NEAR(s.dy, p[i].dy, 1e-9);
      CHECK_NEAR(s.angle, p[i].angle, 1e-12);
    }
  }
}

TEST(alternating_jitter_is_removed) {
  std::deque<Similarity> p;
  for (int i = 0; i < 40; ++i) {
    Similarity s;
    s.dx = (i % 2) ? 1.0 : -1.0;
    p.push_back(s);
  }
  const Similarity s = gaussian_smooth_at(p, 20, gaussian_weights(7, 4.0));
  CHECK_LT(std::fabs(s.dx), 0.02);
  // sigma 0.5 (the thesis' figure) leaves most of it: a reason for the default.
  const Similarity t = gaussian_smooth_at(p, 20, gaussian_weights(7, 0.5));
  CHECK_LT(0.5, std::fabs(t.dx));
}

TEST_MAIN()
