#include "fast_warp.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define STABLEFLOW_FAST_WARP_AVX2 1
#include <immintrin.h>
// Compiled for AVX2 whatever the build's baseline; run only when the CPU
// has it (avx2_available).
#define STABLEFLOW_AVX2 __attribute__((target("avx2")))
#endif

namespace stableflow {

namespace {

// The fixed point of OpenCV's warpAffine with INTER_LINEAR: coordinates
// are rounded to 1/1024 pixel, then cut to 1/32 pixel (half a 1/32 step is
// added first, so the cut rounds), and the bilinear weights are products
// of 1/32 fractions.  Keeping its arithmetic is what keeps the outputs
// within a grey level on any picture, sharp edges and noise included: a
// different rounding of the position would move an edge by 1/32 pixel,
// which is 8 grey levels across a black-white step.
constexpr int kCoordBits = 10;
constexpr int kFracBits = 5;
constexpr int kFrac = 1 << kFracBits;  // 32 sub-pixel positions
constexpr int kCoordScale = 1 << kCoordBits;
constexpr int kCoordRound = kCoordScale / kFrac / 2;
constexpr int kWeightBits = 2 * kFracBits;  // weights sum to 1024

// The source coordinates of one output row: pixel x of the row samples
// (row_x + x_step[x], row_y + y_step[x]) in 1/1024 pixel.  The steps
// depend on x alone, so they are computed once a frame.
struct RowMap {
  int row_x, row_y;
  const int* x_step;
  const int* y_step;
};

// One output pixel's source position: integer pixel and 1/32 fraction.
struct Tap {
  int x, y, fx, fy;
};

inline Tap tap_of(const RowMap& r, int x) {
  const int sx = (r.row_x + r.x_step[x]) >> (kCoordBits - kFracBits);
  const int sy = (r.row_y + r.y_step[x]) >> (kCoordBits - kFracBits);
  return {sx >> kFracBits, sy >> kFracBits, sx & (kFrac - 1), sy & (kFrac - 1)};
}

// Horizontal then vertical interpolation; the same sum as OpenCV's four
// products of weights (its weights are these times 32, its rounding the
// same at that scale).
inline uchar blend(int v00, int v01, int v10, int v11, int fx, int fy) {
  const int top = v00 * (kFrac - fx) + v01 * fx;
  const int bottom = v10 * (kFrac - fx) + v11 * fx;
  return static_cast<uchar>(
      (top * (kFrac - fy) + bottom * fy + (1 << (kWeightBits - 1))) >>
      kWeightBits);
}

// The inverse of `forward` as warpAffine computes it, operation for
// operation, so that the rounding to 1/1024 pixel falls the same way.
cv::Matx23d inverse_as_warp_affine(const cv::Matx23d& f) {
  double d = f(0, 0) * f(1, 1) - f(0, 1) * f(1, 0);
  d = d != 0 ? 1. / d : 0;
  const double a00 = f(1, 1) * d, a11 = f(0, 0) * d;
  const double a01 = f(0, 1) * -d, a10 = f(1, 0) * -d;
  const double b0 = -a00 * f(0, 2) - a01 * f(1, 2);
  const double b1 = -a10 * f(0, 2) - a11 * f(1, 2);
  return {a00, a01, b0, a10, a11, b1};
}

int to_fixed(double v) { return static_cast<int>(std::lrint(v)); }

// The per-column steps, kept per thread: reused from frame to frame.
struct StepTables {
  std::vector<int> x_step, y_step;
};

StepTables& step_tables(const cv::Matx23d& inverse, int width) {
  thread_local StepTables tables;
  tables.x_step.resize(width);
  tables.y_step.resize(width);
  for (int x = 0; x < width; ++x) {
    tables.x_step[x] = to_fixed(inverse(0, 0) * x * kCoordScale);
    tables.y_step[x] = to_fixed(inverse(1, 0) * x * kCoordScale);
  }
  return tables;
}

// All four taps inside the source: no bounds to check.
inline bool interior(const Tap& t, const cv::Mat& src) {
  return static_cast<unsigned>(t.x) < static_cast<unsigned>(src.cols - 1) &&
         static_cast<unsigned>(t.y) < static_cast<unsigned>(src.rows - 1);
}

// A pixel with a tap outside the source: warpAffine's border rules, tap by
// tap (replicated: the nearest edge pixel; constant: `fill`).
uchar border_pixel(const cv::Mat& src, const Tap& t, bool replicate,
                   uchar fill) {
  const int w = src.cols, h = src.rows;
  if (!replicate && (t.x >= w || t.x + 1 < 0 || t.y >= h || t.y + 1 < 0))
    return fill;
  auto value = [&](int x, int y) -> int {
    if (replicate)
      return src.ptr(std::clamp(y, 0, h - 1))[std::clamp(x, 0, w - 1)];
    const bool inside = x >= 0 && x < w && y >= 0 && y < h;
    return inside ? src.ptr(y)[x] : fill;
  };
  return blend(value(t.x, t.y), value(t.x + 1, t.y), value(t.x, t.y + 1),
               value(t.x + 1, t.y + 1), t.fx, t.fy);
}

void interior_scalar(const cv::Mat& src, const RowMap& r, int from, int to,
                     uchar* out) {
  const size_t step = src.step;
  for (int x = from; x <= to; ++x) {
    const Tap t = tap_of(r, x);
    const uchar* p = src.ptr(t.y) + t.x;
    out[x] = blend(p[0], p[1], p[step], p[step + 1], t.fx, t.fy);
  }
}

#ifdef STABLEFLOW_FAST_WARP_AVX2

// The source window of 8 consecutive output pixels: 16 bytes of two or
// three rows that hold all their taps.
struct Window {
  int x, y;       // the window's first byte: column, top row
  bool two_rows;  // some taps start one row lower
};

// Coordinates are monotonic along a row, so the group's ends bound it;
// windows_fit (once a frame) has made sure that the 16 bytes suffice.
inline Window window_of(const cv::Mat& src, const RowMap& r, int x) {
  const int left = (r.row_x + r.x_step[x]) >> kCoordBits;
  const int y_first = (r.row_y + r.y_step[x]) >> kCoordBits;
  const int y_last = (r.row_y + r.y_step[x + 7]) >> kCoordBits;
  // Never read past the row's end: near it the window starts earlier.
  return {std::min(left, src.cols - 16), std::min(y_first, y_last),
          y_first != y_last};
}

STABLEFLOW_AVX2 inline __m256i load_windows(const uchar* group0,
                                            const uchar* group1) {
  const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group0));
  const __m128i hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(group1));
  return _mm256_inserti128_si256(_mm256_castsi128_si256(lo), hi, 1);
}

// Two vectors of 8 int32 (pixels 0-7, 8-15) as 16 int16 in pixel order.
STABLEFLOW_AVX2 inline __m256i pack_pixels(__m256i lo, __m256i hi) {
  return _mm256_permute4x64_epi64(_mm256_packs_epi32(lo, hi), 0xD8);
}

// 8 source coordinates in 1/32 pixel, from `origin` (a window's corner,
// in pixels): small enough for int16.
STABLEFLOW_AVX2 inline __m256i relative8(int row, const int* steps,
                                         int origin) {
  const __m256i s = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(steps));
  const __m256i from = _mm256_set1_epi32(row - (origin << kCoordBits));
  return _mm256_srai_epi32(_mm256_add_epi32(from, s), kCoordBits - kFracBits);
}

// (top, bottom) int16 pairs against their weights, rounded to 8 bits.
STABLEFLOW_AVX2 inline __m256i vertical8(__m256i top_bottom, __m256i wy) {
  const __m256i round = _mm256_set1_epi32(1 << (kWeightBits - 1));
  return _mm256_srai_epi32(
      _mm256_add_epi32(_mm256_madd_epi16(top_bottom, wy), round), kWeightBits);
}

// 16 output pixels whose two groups of 8 have windows w0, w1.
STABLEFLOW_AVX2 void blend16(const cv::Mat& src, const RowMap& r, int x,
                             const Window& w0, const Window& w1, uchar* out) {
  // Positions within the windows, in 1/32 pixel: the whole part is a byte
  // offset (x) or the row below (y), the rest the weight.
  const __m256i rx = pack_pixels(relative8(r.row_x, r.x_step + x, w0.x),
                                 relative8(r.row_x, r.x_step + x + 8, w1.x));
  const __m256i ry = pack_pixels(relative8(r.row_y, r.y_step + x, w0.y),
                                 relative8(r.row_y, r.y_step + x + 8, w1.y));
  const __m256i frac = _mm256_set1_epi16(kFrac - 1);
  const __m256i full = _mm256_set1_epi16(kFrac);
  const __m256i offset = _mm256_srli_epi16(rx, kFracBits);
  const __m256i fx = _mm256_and_si256(rx, frac);
  const __m256i lower = _mm256_cmpgt_epi16(ry, frac);
  const __m256i fy = _mm256_and_si256(ry, frac);
  // Shuffle control: byte pairs (offset, offset + 1), the left and right taps.
  const __m256i pairs = _mm256_add_epi16(
      _mm256_add_epi16(offset, _mm256_slli_epi16(offset, 8)),
      _mm256_set1_epi16(0x0100));

  const size_t step = src.step;
  const uchar* p0 = src.ptr(w0.y) + w0.x;
  const uchar* p1 = src.ptr(w1.y) + w1.x;
  const __m256i row0 = _mm256_shuffle_epi8(load_windows(p0, p1), pairs);
  const __m256i row1 =
      _mm256_shuffle_epi8(load_windows(p0 + step, p1 + step), pairs);
  // A third row only where a group needs it: it may be past the last row.
  const __m256i row2 = _mm256_shuffle_epi8(
      load_windows(w0.two_rows ? p0 + 2 * step : p0 + step,
                   w1.two_rows ? p1 + 2 * step : p1 + step),
      pairs);
  const __m256i top = _mm256_blendv_epi8(row0, row1, lower);
  const __m256i bottom = _mm256_blendv_epi8(row1, row2, lower);

  // Horizontal: byte weights (32 - fx, fx) against the tap pairs.
  const __m256i wx =
      _mm256_or_si256(_mm256_sub_epi16(full, fx), _mm256_slli_epi16(fx, 8));
  const __m256i h_top = _mm256_maddubs_epi16(top, wx);
  const __m256i h_bottom = _mm256_maddubs_epi16(bottom, wx);

  // Vertical: (top, bottom) against (32 - fy, fy), both interleaved alike
  // (unpack works within 128-bit lanes: pixels 0-3 with 8-11, then 4-7
  // with 12-15).
  const __m256i gy = _mm256_sub_epi16(full, fy);
  const __m256i v_lo = vertical8(_mm256_unpacklo_epi16(h_top, h_bottom),
                                 _mm256_unpacklo_epi16(gy, fy));
  const __m256i v_hi = vertical8(_mm256_unpackhi_epi16(h_top, h_bottom),
                                 _mm256_unpackhi_epi16(gy, fy));
  const __m256i bytes = _mm256_packus_epi16(_mm256_packs_epi32(v_lo, v_hi),
                                            _mm256_setzero_si256());
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x),
                   _mm256_castsi256_si128(_mm256_permute4x64_epi64(bytes, 0x08)));
}

// The interior with windows_fit: 16 pixels at a time, the rest one by one.
STABLEFLOW_AVX2 void interior_avx2(const cv::Mat& src, const RowMap& r,
                                   int from, int to, uchar* out) {
  int x = from;
  for (; x + 15 <= to; x += 16)
    blend16(src, r, x, window_of(src, r, x), window_of(src, r, x + 8), out);
  interior_scalar(src, r, x, to, out);
}

bool avx2_available() {
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
}

#else

bool avx2_available() { return false; }

#endif

// Whether every 8 consecutive interior pixels of the output have their
// taps in 16 bytes of two or three rows, as blend16 needs: the source
// advances at most 1.5 pixels a pixel (a zoom above 2/3) and less than one
// row over 8 pixels (a rotation below about 7 degrees), with the slack of
// the rounding to 1/32 pixel.  No mirror: the window starts at the
// group's first pixel.
bool windows_fit(const cv::Matx23d& inverse, const cv::Mat& src) {
  return src.cols >= 16 && inverse(0, 0) > 0 && inverse(0, 0) <= 1.5 &&
         7 * std::fabs(inverse(1, 0)) + 0.05 < 1;
}

void warp_row(const cv::Mat& src, const RowMap& r, int width, bool replicate,
              uchar fill, bool vectorize, uchar* out) {
  // Coordinates are monotonic along the row, so the interior is one span:
  // walk in from both ends over the border pixels.
  int first = 0;
  for (Tap t; first < width && !interior(t = tap_of(r, first), src); ++first)
    out[first] = border_pixel(src, t, replicate, fill);
  int last = width - 1;
  for (Tap t; last >= first && !interior(t = tap_of(r, last), src); --last)
    out[last] = border_pixel(src, t, replicate, fill);
  if (first > last) return;
#ifdef STABLEFLOW_FAST_WARP_AVX2
  if (vectorize) {
    interior_avx2(src, r, first, last, out);
    return;
  }
#endif
  interior_scalar(src, r, first, last, out);
}

}  // namespace

bool fast_warp_vectorized() { return avx2_available(); }

bool fast_warp_is_faster(const cv::Mat& src, const cv::Matx23d& forward) {
  return avx2_available() && windows_fit(inverse_as_warp_affine(forward), src);
}

bool fast_warp_supported(const cv::Mat& src, const cv::Mat& dst,
                         const cv::Matx23d& forward) {
  if (src.type() != CV_8UC1 || dst.type() != CV_8UC1 || src.empty() ||
      dst.empty() || src.data == dst.data)
    return false;
  // warpAffine keeps source pixels in 16-bit coordinates.
  if (src.cols >= 0x7fff || src.rows >= 0x7fff) return false;
  const cv::Matx23d m = inverse_as_warp_affine(forward);
  // Every fixed-point sum, at the output's corners (the map is affine, so
  // they bound it), well inside 32 bits.
  const double limit = 1 << 30;
  for (double x : {0.0, dst.cols - 1.0})
    for (double y : {0.0, dst.rows - 1.0})
      for (int i = 0; i < 2; ++i) {
        const double row = std::fabs((m(i, 1) * y + m(i, 2)) * kCoordScale);
        const double col = std::fabs(m(i, 0) * x * kCoordScale);
        if (!(row + col + kCoordRound < limit)) return false;  // NaN too
      }
  return true;
}

namespace {

// Output rows [from, to) of the warp by `inverse`.
void warp_rows(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& m,
               const StepTables& steps, bool replicate, uchar fill,
               bool vector_rows, int from, int to) {
  for (int y = from; y < to; ++y) {
    const RowMap r{to_fixed((m(0, 1) * y + m(0, 2)) * kCoordScale) + kCoordRound,
                   to_fixed((m(1, 1) * y + m(1, 2)) * kCoordScale) + kCoordRound,
                   steps.x_step.data(), steps.y_step.data()};
    warp_row(src, r, dst.cols, replicate, fill, vector_rows, dst.ptr(y));
  }
}

}  // namespace

void fast_warp(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& forward,
               bool replicate, uchar fill, bool vectorize) {
  CV_Assert(fast_warp_supported(src, dst, forward));
  const cv::Matx23d m = inverse_as_warp_affine(forward);
  const StepTables& steps = step_tables(m, dst.cols);
  const bool vector_rows =
      vectorize && avx2_available() && windows_fit(m, src);
  warp_rows(src, dst, m, steps, replicate, fill, vector_rows, 0, dst.rows);
}

void fast_warp_parallel(const cv::Mat& src, cv::Mat& dst,
                        const cv::Matx23d& forward, bool replicate,
                        uchar fill) {
  CV_Assert(fast_warp_supported(src, dst, forward));
  const cv::Matx23d m = inverse_as_warp_affine(forward);
  // The tables of the calling thread, read by all.
  const StepTables& steps = step_tables(m, dst.cols);
  const bool vector_rows = avx2_available() && windows_fit(m, src);
  cv::parallel_for_(cv::Range(0, dst.rows), [&](const cv::Range& rows) {
    warp_rows(src, dst, m, steps, replicate, fill, vector_rows, rows.start,
              rows.end);
  });
}

}  // namespace stableflow
