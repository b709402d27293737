// A small in-process stand-in for a capture, for the photometric fit's test and sweep: each
// camera of a truth rig renders a smooth colour scene through its lens, its vignetting, gain
// and colour gains, with seeded noise, into receiver codes (interleaved RGB, as loadRawFrames
// gives them).
#pragma once

#include "camhead/calib/photometric_fit.hpp"
#include "camhead/calib/rig.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace camhead::test {

// Linear scene radiance per channel, slowly varying with the direction (0.15 .. 0.6).
inline std::array<double, 3> photometricScene(const Eigen::Vector3d& d)
{
    return {0.38 + 0.12 * std::sin(2.1 * d.x() + 0.7) * std::cos(1.3 * d.z()) + 0.06 * d.y(),
            0.40 + 0.10 * std::cos(1.7 * d.y() - 0.4) + 0.08 * d.z(),
            0.36 + 0.11 * std::sin(1.9 * d.z() + 1.1 * d.x()) - 0.05 * d.y()};
}

struct RenderedCapture {
    std::vector<std::vector<std::uint16_t>> rgb; // per camera
    std::vector<calib::PhotometricFrame> frames;
};

// Codes = black + radiance x gain x colour / V x scale + noise (sigma codes), rounded and
// clipped to [0, white]; pixels outside the field of view are black.
inline RenderedCapture renderPhotometric(const calib::Rig& truth, std::uint64_t seed, double sigma = 1.5,
                                         unsigned black = 64, unsigned white = 1023, double scale = 1100)
{
    RenderedCapture out;
    out.rgb.resize(truth.cameras.size());
    std::uint64_t state = seed * 0x9e3779b97f4a7c15ull + 1;
    auto uniform = [&state] {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    for (std::size_t i = 0; i < truth.cameras.size(); ++i) {
        const auto& cam = truth.cameras[i];
        auto& rgb = out.rgb[i];
        rgb.assign(std::size_t(cam.width) * std::size_t(cam.height) * 3, std::uint16_t(black));
        for (int y = 0; y < cam.height; ++y)
            for (int x = 0; x < cam.width; ++x) {
                const Eigen::Vector2d p(x, y);
                const Eigen::Vector3d d = cam.unproject(p);
                if (!d.allFinite() || !cam.inFieldOfView(d))
                    continue;
                const auto radiance = photometricScene(d);
                const double falloff = 1 / cam.vignettingGain(p);
                for (std::size_t c = 0; c < 3; ++c) {
                    // Two uniforms make a triangular deviate of variance 1/6: close enough to
                    // Gaussian for read noise, and the same on every platform.
                    const double noise = (uniform() + uniform() - 1) * sigma * std::sqrt(6.0);
                    const double code = black + radiance[c] * cam.gain * cam.colour[c] * falloff * scale + noise;
                    rgb[(std::size_t(y) * std::size_t(cam.width) + std::size_t(x)) * 3 + c] =
                        std::uint16_t(std::clamp(code, 0.0, double(white)) + 0.5);
                }
            }
        calib::PhotometricFrame f;
        f.width = cam.width;
        f.height = cam.height;
        f.rgb = rgb;
        f.black = black;
        f.white = white;
        out.frames.push_back(f);
    }
    return out;
}

// Per camera and channel, the truth's sensitivity gain x colour over its geometric mean over
// the cameras: what the fit can recover (its gauge).
inline std::vector<std::array<double, 3>> gaugedSensitivity(const calib::Rig& rig)
{
    std::array<double, 3> meanLog{};
    for (const auto& c : rig.cameras)
        for (std::size_t k = 0; k < 3; ++k)
            meanLog[k] += std::log(c.gain * c.colour[k]) / double(rig.cameras.size());
    std::vector<std::array<double, 3>> out;
    for (const auto& c : rig.cameras) {
        std::array<double, 3> s{};
        for (std::size_t k = 0; k < 3; ++k)
            s[k] = std::exp(std::log(c.gain * c.colour[k]) - meanLog[k]);
        out.push_back(s);
    }
    return out;
}

// Largest |a / b - 1| over cameras and channels of two gauged sensitivities.
inline double worstSensitivityError(const std::vector<std::array<double, 3>>& a,
                                    const std::vector<std::array<double, 3>>& b)
{
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (std::size_t k = 0; k < 3; ++k)
            worst = std::max(worst, std::abs(a[i][k] / b[i][k] - 1));
    return worst;
}

} // namespace camhead::test
