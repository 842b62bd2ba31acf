// Second pass: a centred Gaussian low-pass over a window of frames.
#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include "types.h"

namespace stableflow {

// Weights for offsets -radius..radius (index j + radius), not normalised.
std::vector<double> gaussian_weights(int radius, double sigma);

// The weighted mean of path[position - radius .. position + radius] over the
// entries that exist.  Normalising over what exists is what keeps the start
// and the end of a stream, where the window is cut, free of a pull to zero.
Similarity gaussian_smooth_at(const std::deque<Similarity>& path,
                              size_t position,
                              const std::vector<double>& weights);

}  // namespace stableflow
