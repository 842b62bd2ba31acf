// Second pass: a centred Gaussian low-pass over a window of frames.
#pragma once

#include <vector>

namespace stableflow {

// Weights for offsets -radius..radius (index j + radius), not normalised:
// callers normalise over the frames that exist, which is what keeps the
// start and the end of a stream (where the window is cut) unbiased.
std::vector<double> gaussian_weights(int radius, double sigma);

}  // namespace stableflow
