#include "gaussian_window.h"

#include <cmath>

namespace stableflow {

std::vector<double> gaussian_weights(int radius, double sigma) {
  std::vector<double> w(2 * radius + 1, 1.0);
  if (radius == 0) return w;
  const double s = sigma > 1e-6 ? sigma : 1e-6;
  for (int j = -radius; j <= radius; ++j)
    w[j + radius] = std::exp(-0.5 * (j * j) / (s * s));
  return w;
}

Similarity gaussian_smooth_at(const std::deque<Similarity>& path,
                              size_t position,
                              const std::vector<double>& weights) {
  const long radius = static_cast<long>(weights.size() / 2);
  const long p = static_cast<long>(position);
  const long n = static_cast<long>(path.size());
  Similarity sum;
  double weight_sum = 0.0;
  for (long j = -radius; j <= radius; ++j) {
    const long q = p + j;
    if (q < 0 || q >= n) continue;
    sum = sum + path[q] * weights[j + radius];
    weight_sum += weights[j + radius];
  }
  return weight_sum > 0.0 ? sum * (1.0 / weight_sum) : Similarity();
}

}  // namespace stableflow
