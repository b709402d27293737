// Exposure brackets rendered by an emulated sensor (SensorRenderer) looking at a wide synthetic scene.
#pragma once

#include "camhead/exposure/response.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace camhead::exposure::test {

namespace emu = camhead::hal::emu;

// A sensor whose pixels look at the texels of an equirectangular map one to one.
class MapOptics final : public emu::SensorOptics {
public:
    MapOptics(int w, int h) : w_(w), h_(h) {}
    int width() const override { return w_; }
    int height() const override { return h_; }
    bool pixelRay(double px, double py, emu::Direction& d) const override
    {
        d = emu::RadianceMap::mapToDirection(px, py, w_, h_);
        return true;
    }
    double vignetting(double, double) const override { return 1; }

private:
    int w_, h_;
};

// Radiance spanning 12 stops across the width, modulated down the height.
inline emu::RadianceMap wideScene(int w, int h)
{
    std::vector<float> rgb;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double stops = -11.0 + 12.0 * (x + 0.5) / w + 0.7 * std::sin(y * 0.4);
            const auto v = float(std::exp2(stops));
            rgb.insert(rgb.end(), {v, v, v});
        }
    return emu::RadianceMap(w, h, std::move(rgb));
}

inline std::vector<BracketImage> renderBracket(const emu::SensorPhysics& physics, const std::vector<double>& times)
{
    const int w = 128, h = 64;
    static const emu::RadianceMap scene = wideScene(w, h);
    MapOptics optics(w, h);
    emu::SensorRenderer renderer;
    renderer.prepare(optics, &scene, false);
    std::vector<BracketImage> images;
    for (std::size_t j = 0; j < times.size(); ++j) {
        BracketImage im{w, h, 1, std::vector<std::uint16_t>(std::size_t(w * h)), times[j]};
        const double t = times[j];
        renderer.render(physics, j + 1, [t](int) { return t; }, 1.0, nullptr, im.codes);
        images.push_back(std::move(im));
    }
    return images;
}

// RMS of recovered minus true g (channel 0) over codes from..to of the
// curve's levels, over the true curve's range there; the curve's codes are
// the top bits of the sensor's 10-bit codes.
inline double normalizedRms(const ResponseCurve& curve, const emu::SensorPhysics& physics, int from, int to)
{
    const double full = 1023.0 - physics.blackLevel;
    const double perLevel = 1024.0 / curve.levels;
    auto trueG = [&](int z) {
        return std::log(physics.inverseRespond(((z + 0.5) * perLevel - 0.5 - double(physics.blackLevel)) / full));
    };
    const double mid = trueG(curve.levels / 2);
    double sum = 0, lo = 1e300, hi = -1e300;
    for (int z = from; z <= to; ++z) {
        const double t = trueG(z) - mid;
        const double d = curve.g[0][std::size_t(z)] - t;
        sum += d * d;
        lo = std::min(lo, t);
        hi = std::max(hi, t);
    }
    return std::sqrt(sum / (to - from + 1)) / (hi - lo);
}

} // namespace camhead::exposure::test
