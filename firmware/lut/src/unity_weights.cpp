// Largest-remainder quantization of blending weights.
#include "camhead/lut/unity_weights.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace camhead::lut {

void quantizeUnitySum(std::span<const double> weights, std::uint32_t unity,
                      std::span<std::uint32_t> quantized)
{
    double sum = 0;
    for (double w : weights)
        sum += std::max(w, 0.0);
    std::fill(quantized.begin(), quantized.end(), 0u);
    if (weights.empty() || !(sum > 0))
        return;
    constexpr std::size_t kMax = 16;
    std::array<double, kMax> remainder; // the first n are written below
    const std::size_t n = std::min(weights.size(), kMax);
    std::uint32_t total = 0;
    const double scale = unity / sum; // one division for all
    for (std::size_t i = 0; i < n; ++i) {
        const double exact = std::max(weights[i], 0.0) * scale;
        // 0 <= exact <= unity: truncation is floor, without a libm call.
        const double floored = double(static_cast<std::uint32_t>(exact));
        quantized[i] = static_cast<std::uint32_t>(floored);
        remainder[i] = exact - floored;
        total += quantized[i];
    }
    // Hand the missing units to the largest remainders (lowest index on ties).
    while (total < unity) {
        std::size_t best = 0;
        for (std::size_t i = 1; i < n; ++i)
            if (remainder[i] > remainder[best])
                best = i;
        ++quantized[best];
        remainder[best] = -1;
        ++total;
    }
}

} // namespace camhead::lut
