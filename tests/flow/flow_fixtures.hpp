// Synthetic moving textures with known flow, and error measures, for the flow tests.
#pragma once

#include "camhead/flow/flow_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace camhead::flow::test {

// A band-limited random texture that can be sampled anywhere: a sum of
// sinusoids with periods from 6 to 40 pixels, intensities in [0, 255].
class Texture {
public:
    explicit Texture(unsigned seed, int waves = 24)
    {
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> angle(0, 2 * M_PI), period(6, 40);
        for (int i = 0; i < waves; ++i) {
            const double a = angle(rng), p = period(rng);
            waves_.push_back({std::cos(a) * 2 * M_PI / p, std::sin(a) * 2 * M_PI / p, angle(rng)});
        }
    }
    double operator()(double x, double y) const
    {
        double s = 0;
        for (const Wave& w : waves_)
            s += std::sin(w.kx * x + w.ky * y + w.phase);
        return 127.5 + 110.0 * s / std::sqrt(double(waves_.size()) * 2.0);
    }
    // 8-bit frame of the texture translated by (dx, dy): frame(x) = tex(x - d).
    std::vector<std::uint8_t> frame(int w, int h, double dx, double dy) const
    {
        std::vector<std::uint8_t> out(std::size_t(w) * h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                out[std::size_t(y) * w + x] = static_cast<std::uint8_t>(
                    std::clamp(std::lround((*this)(x - dx, y - dy)), 0L, 255L));
        return out;
    }

private:
    struct Wave {
        double kx, ky, phase;
    };
    std::vector<Wave> waves_;
};

// Mean endpoint error against a constant flow, `margin` pixels from each edge ignored.
inline double meanEndpointError(const FlowField& f, double u, double v, int margin)
{
    double sum = 0;
    long n = 0;
    for (int y = margin; y < f.u.height - margin; ++y)
        for (int x = margin; x < f.u.width - margin; ++x) {
            sum += std::hypot(f.u.at(x, y) - u, f.v.at(x, y) - v);
            ++n;
        }
    return sum / double(n);
}

} // namespace camhead::flow::test
