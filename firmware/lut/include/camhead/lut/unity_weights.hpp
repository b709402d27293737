// Quantizes blending weights to fixed point so that they sum exactly to one.
#pragma once

#include <cstdint>
#include <span>

namespace camhead::lut {

// Writes round(weights[i] * (unity / sum)) adjusted by the largest-remainder
// method so that the results sum to exactly `unity` (ties go to the lower
// index, so the result is deterministic). All-zero or empty input gives zeros.
void quantizeUnitySum(std::span<const double> weights, std::uint32_t unity,
                      std::span<std::uint32_t> quantized);

} // namespace camhead::lut
