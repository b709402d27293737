// Test optics and scenes for the emulated sensors: a tiny pinhole looking
// along +x (64x48 pixels, f = 32 px) and a uniform grey scene.
#pragma once

#include "camhead/hal/emu/optics.hpp"
#include "camhead/hal/emu/scene.hpp"

#include <cmath>
#include <memory>
#include <vector>

namespace camhead::hal::emu::test {

class TinyPinhole final : public SensorOptics {
public:
    int width() const override { return 64; }
    int height() const override { return 48; }
    bool pixelRay(double px, double py, Direction& d) const override
    {
        const double x = 32.0, y = -(px - 32.0), z = -(py - 24.0);
        const double n = std::sqrt(x * x + y * y + z * z);
        d = {x / n, y / n, z / n};
        return true;
    }
    double vignetting(double, double) const override { return 1.0; }
};

// A uniform grey scene of linear value `level`.
inline std::shared_ptr<RadianceMap> uniformScene(float level)
{
    return std::make_shared<RadianceMap>(8, 4, std::vector<float>(8 * 4 * 3, level));
}

} // namespace camhead::hal::emu::test
