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

}  // namespace stableflow
