// The fast warp against OpenCV's warpAffine (INTER_LINEAR): within one grey
// level on every pixel, on pictures where a wrong interpolation shows.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include <opencv2/imgproc.hpp>

#include "check.h"
#include "stableflow/fast_warp.h"
#include "stableflow/warper.h"

using namespace stableflow;

// Every operator new of this test program, counted: fast_warp's buffers
// are std::vectors, so an allocation per frame would show here.
static std::atomic<long> allocations{0};

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

// Uniform noise: every pixel an edge, so an error of position or weight
// anywhere moves the output by many grey levels.
cv::Mat noise(cv::Size size, unsigned seed) {
  cv::Mat m(size, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// Smooth gradients and sharp edges, like footage.
cv::Mat scene(cv::Size size) {
  cv::Mat m(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      m.at<uchar>(y, x) = static_cast<uchar>(
          (x * 7 + y * 3) % 256 ^ (((x / 13 + y / 11) & 1) ? 0xC0 : 0));
  return m;
}

cv::Matx23d correction(double degrees, double zoom, double dx, double dy,
                       cv::Size frame, cv::Size plane) {
  Similarity c;
  c.angle = degrees * CV_PI / 180;
  c.dx = dx;
  c.dy = dy;
  return plane_warp_matrix(c, zoom, frame, plane);
}

struct Difference {
  double largest;
  double exact_share;
};

Difference compare(const cv::Mat& src, const cv::Matx23d& forward,
                   bool replicate, bool vectorize) {
  const uchar fill = 16;
  cv::Mat expected(src.size(), CV_8UC1), actual(src.size(), CV_8UC1);
  cv::warpAffine(src, expected, cv::Mat(forward), expected.size(),
                 cv::INTER_LINEAR,
                 replicate ? cv::BORDER_REPLICATE : cv::BORDER_CONSTANT,
                 cv::Scalar(fill));
  CHECK(fast_warp_supported(src, actual, forward));
  fast_warp(src, actual, forward, replicate, fill, vectorize);
  cv::Mat diff;
  cv::absdiff(expected, actual, diff);
  double largest;
  cv::minMaxLoc(diff, nullptr, &largest);
  const double exact =
      1.0 - static_cast<double>(cv::countNonZero(diff)) / diff.total();
  return {largest, exact};
}

// Every pixel of the plane, border included, within 1 of warpAffine.
void check_close(const cv::Mat& src, const cv::Matx23d& forward,
                 const char* what) {
  for (bool replicate : {true, false})
    for (bool vectorize : {true, false}) {
      const Difference d = compare(src, forward, replicate, vectorize);
      if (d.largest > 1)
        std::printf("  %s (%s, %s): off by %.0f\n", what,
                    replicate ? "replicate" : "constant",
                    vectorize ? "vector" : "scalar", d.largest);
      CHECK(d.largest <= 1);
      // Not merely close: the same arithmetic, so nearly every pixel is
      // exact (a loose interpolation would be close on smooth pictures).
      CHECK(d.exact_share > 0.999);
    }
}

}  // namespace

TEST(matches_warp_affine_on_stabilizer_corrections) {
  const cv::Size frame(640, 360), chroma(320, 180);
  const cv::Mat luma = noise(frame, 1), half = noise(chroma, 2);
  for (double degrees : {-3.0, -0.7, 0.2, 1.5, 4.0})
    for (double zoom : {1.0, 1.07, 1.2})
      for (double shift : {-23.5, 0.3, 31.0}) {
        char what[96];
        std::snprintf(what, sizeof what, "%.1f deg, zoom %.2f, shift %.1f",
                      degrees, zoom, shift);
        check_close(luma, correction(degrees, zoom, shift, -0.6 * shift,
                                     frame, frame), what);
        check_close(half, correction(degrees, zoom, shift, -0.6 * shift,
                                     frame, chroma), what);
      }
}

TEST(matches_warp_affine_at_the_limits_of_the_windows) {
  // Just inside what the vectorized rows take (fast_warp_is_faster): the
  // taps of 8 pixels span 15 bytes and two row pairs.
  const cv::Size size(320, 180);
  const cv::Mat src = noise(size, 6);
  const cv::Matx23d steep = correction(7.0, 1.0, 4.0, -3.0, size, size);
  const cv::Matx23d shrinking = correction(0.5, 0.67, 2.0, 1.0, size, size);
  CHECK(fast_warp_is_faster(src, steep) == fast_warp_vectorized());
  CHECK(fast_warp_is_faster(src, shrinking) == fast_warp_vectorized());
  check_close(src, steep, "7 deg");
  check_close(src, shrinking, "zoom 0.67");
  CHECK(!fast_warp_is_faster(src, correction(9.0, 1.0, 0, 0, size, size)));
  CHECK(!fast_warp_is_faster(src, correction(0, 0.6, 0, 0, size, size)));
}

TEST(matches_warp_affine_on_footage_like_planes) {
  const cv::Size size(1280, 720);
  check_close(scene(size), correction(2.0, 1.1, 12.0, -7.0, size, size),
              "scene");
}

TEST(matches_warp_affine_where_the_windows_do_not_fit) {
  // Steep rotations, a zoom out and a mirror: the 16-pixel windows fail
  // and the pixels go one by one.
  const cv::Size size(200, 120);
  const cv::Mat src = noise(size, 3);
  check_close(src, correction(25.0, 1.0, 3.0, 2.0, size, size), "25 deg");
  check_close(src, correction(-90.0, 1.0, 0.0, 0.0, size, size), "-90 deg");
  check_close(src, correction(0.5, 0.4, 0.0, 0.0, size, size), "zoom 0.4");
  check_close(src, cv::Matx23d(-1, 0, 199, 0, 1, 0), "mirror");
}

TEST(matches_warp_affine_on_small_and_odd_planes) {
  for (cv::Size size : {cv::Size(53, 37), cv::Size(17, 9), cv::Size(10, 7),
                        cv::Size(2, 2), cv::Size(1, 1)}) {
    const cv::Mat src = noise(size, 4);
    check_close(src, correction(1.0, 1.05, 1.3, -0.8, size, size), "small");
  }
}

TEST(matches_warp_affine_on_integer_and_pure_shifts) {
  // Fractions of zero: the weights' corner case.
  const cv::Size size(320, 180);
  const cv::Mat src = noise(size, 5);
  check_close(src, cv::Matx23d(1, 0, 5, 0, 1, -3), "integer shift");
  check_close(src, cv::Matx23d(1, 0, 0.25, 0, 1, 0.75), "sub-pixel shift");
  check_close(src, correction(0.0, 1.0, 500.0, 0.0, size, size),
              "shifted out of view");
}

TEST(rows_shared_among_threads_give_the_same_output) {
  const cv::Size size(640, 360);
  const cv::Mat src = noise(size, 8);
  const cv::Matx23d m = correction(1.7, 1.08, -9.0, 5.0, size, size);
  cv::Mat one(size, CV_8UC1), shared(size, CV_8UC1);
  fast_warp(src, one, m, false, 16);
  fast_warp_parallel(src, shared, m, false, 16);
  CHECK(cv::countNonZero(one != shared) == 0);
}

TEST(allocates_nothing_from_frame_to_frame) {
  const cv::Size size(640, 360);
  const cv::Mat src = noise(size, 7);
  cv::Mat dst(size, CV_8UC1);
  const cv::Matx23d first = correction(1.0, 1.05, 3.0, 2.0, size, size);
  fast_warp(src, dst, first, true, 0);  // the tables are made here
  const long before = allocations.load();
  for (int k = 0; k < 5; ++k)
    fast_warp(src, dst, correction(0.3 * k, 1.1, -k, k, size, size), k % 2, 16);
  CHECK(allocations.load() == before);
}

TEST(declines_what_it_does_not_handle) {
  const cv::Mat gray(10, 10, CV_8UC1, cv::Scalar(0));
  cv::Mat out(10, 10, CV_8UC1);
  const cv::Matx23d shift(1, 0, 1, 0, 1, 0);
  CHECK(fast_warp_supported(gray, out, shift));
  const cv::Mat rgb(10, 10, CV_8UC3);
  cv::Mat rgb_out(10, 10, CV_8UC3);
  CHECK(!fast_warp_supported(rgb, rgb_out, shift));
  cv::Mat same = gray.clone();
  CHECK(!fast_warp_supported(same, same, shift));
  CHECK(!fast_warp_supported(gray, out, cv::Matx23d(NAN, 0, 0, 0, 1, 0)));
  CHECK(!fast_warp_supported(gray, out, cv::Matx23d(1e-9, 0, 0, 0, 1, 0)));
}

int main() {
  std::printf("vectorized interior: %s\n", fast_warp_vectorized() ? "yes" : "no");
  return check::run_all();
}
