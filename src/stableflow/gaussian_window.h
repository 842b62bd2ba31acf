// The Gaussian pass: a centred low-pass over a window of frames.
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include "types.h"

namespace stableflow {

// Weights for offsets -radius..radius (index j + radius), not normalised.
std::vector<double> gaussian_weights(int radius, double sigma);

// The weighted mean of path_at(position - radius .. position + radius) over
// the entries that exist (0 .. count - 1).  Normalising over what exists is
// what keeps the start and the end of a stream, where the window is cut, free
// of a pull to zero.  `path_at(i)` returns entry i's Similarity.
template <typename PathAt>
Similarity gaussian_smooth_at(size_t count, size_t position,
                              const std::vector<double>& weights,
                              PathAt path_at) {
  const long radius = static_cast<long>(weights.size() / 2);
  const long p = static_cast<long>(position);
  const long n = static_cast<long>(count);
  Similarity sum;
  double weight_sum = 0.0;
  for (long j = -radius; j <= radius; ++j) {
    const long q = p + j;
    if (q < 0 || q >= n) continue;
    sum = sum + path_at(static_cast<size_t>(q)) * weights[j + radius];
    weight_sum += weights[j + radius];
  }
  return weight_sum > 0.0 ? sum * (1.0 / weight_sum) : Similarity();
}

inline Similarity gaussian_smooth_at(const std::deque<Similarity>& path,
                                     size_t position,
                                     const std::vector<double>& weights) {
  return gaussian_smooth_at(path.size(), position, weights,
                            [&](size_t i) { return path[i]; });
}

}  // namespace stableflow
