// A simple simulated sensor for exposure-loop tests: fixed scene radiances, linear 10-bit codes, N+k latency.
#pragma once

#include "camhead/exposure/auto_exposure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace camhead::exposure::test {

// Scene: log-normal radiances (median `median` per microsecond at unit gain,
// spread `sigmaStops`), deterministic for a seed.
inline std::vector<double> logNormalScene(std::size_t n, double median, double sigmaStops,
                                          std::uint64_t seed = 7)
{
    std::vector<double> r(n);
    std::uint64_t s = seed * 0x9e3779b97f4a7c15ull | 1;
    for (auto& v : r) {
        // Sum of 12 uniforms: approximately standard normal.
        double z = -6;
        for (int i = 0; i < 12; ++i) {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            z += double((s * 0x2545f4914f6cdd1dull) >> 11) / 9007199254740992.0;
        }
        v = median * std::exp2(sigmaStops * z);
    }
    return r;
}

// Statistics of one frame: level = radiance * total exposure, clipped to
// [0, 1], coded black + level * (1023 - black).
inline FrameStats frameStats(const std::vector<double>& scene, double scale, double totalUs,
                             std::uint64_t frame)
{
    FrameStats st;
    st.frame = frame;
    const double full = 1023.0 - st.black;
    double sum = 0;
    for (double r : scene) {
        const double level = std::clamp(r * scale * totalUs, 0.0, 1.0);
        const double code = std::round(st.black + level * full);
        sum += code;
        st.histogram[std::min<std::size_t>(std::size_t(code) >> 4, 63)]++;
        st.clipHigh += code >= 1023 ? 1 : 0;
    }
    st.mean = sum / double(scene.size());
    return st;
}

} // namespace camhead::exposure::test
