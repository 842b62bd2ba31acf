// A bilinear affine warp of 8-bit single-channel planes, for the small
// rotations, zooms and shifts a stabilizer applies.
//
// It computes the source coordinates with the same fixed-point arithmetic
// as OpenCV's warpAffine with INTER_LINEAR (1/1024 pixel steps rounded to
// 1/32 pixel, weights in 1/1024), so that its output matches warpAffine's
// within a grey level, but it never builds a map: each output row is a
// constant step along the source, its interior (all four taps inside the
// source) is interpolated 16 pixels at a time from a few row windows, and
// only the border pixels take the per-tap bounds checks.
#pragma once

#include <opencv2/core.hpp>

namespace stableflow {

// Whether fast_warp handles this pair: 8-bit single-channel planes, a
// finite map whose fixed-point coordinates fit in 32 bits.  Otherwise the
// caller keeps cv::warpAffine.
bool fast_warp_supported(const cv::Mat& src, const cv::Mat& dst,
                         const cv::Matx23d& forward);

// Warps src into dst (dst keeps its size; distinct memory) by the forward
// map `forward` (input pixel -> output pixel), as cv::warpAffine with
// INTER_LINEAR would, with the edge replicated or, when !replicate, the
// uncovered pixels set to `fill`.  Requires fast_warp_supported.  Works in
// buffers kept per thread, so frames of one size allocate nothing.
// `vectorize` false keeps to the pixel-by-pixel interior (the tests check
// both; the result is the same).
void fast_warp(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& forward,
               bool replicate, uchar fill, bool vectorize = true);

// fast_warp with its rows shared among OpenCV's threads (cv::parallel_for_),
// for comparing with a multi-threaded warpAffine.  The element keeps to
// one thread: several streams a box use the cores better one each.
void fast_warp_parallel(const cv::Mat& src, cv::Mat& dst,
                        const cv::Matx23d& forward, bool replicate,
                        uchar fill);

// Whether the vectorized interior (AVX2) runs on this machine; without it
// the same arithmetic runs one pixel at a time.
bool fast_warp_vectorized();

// Whether fast_warp beats warpAffine here: only its vectorized interior
// does, on this machine and for maps whose rows the 16-byte windows cover
// (zoom above 2/3, rotation below about 7 degrees, no mirror).  One pixel
// at a time it is slower than OpenCV's own vector code.
bool fast_warp_is_faster(const cv::Mat& src, const cv::Matx23d& forward);

}  // namespace stableflow
