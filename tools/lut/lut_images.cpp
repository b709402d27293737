// Coverage and seam maps.
#include "lut_images.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace camhead::tools {

namespace {

// Distinct hues around the colour wheel, golden-angle spaced so that
// neighbouring camera indices differ.
std::array<double, 3> cameraColour(int camera)
{
    const double hue = std::fmod(camera * 137.508, 360.0) / 60.0;
    const double x = 1 - std::abs(std::fmod(hue, 2.0) - 1);
    const int sector = int(hue);
    const std::array<std::array<double, 3>, 6> table{{{1, x, 0}, {x, 1, 0}, {0, 1, x},
                                                       {0, x, 1}, {x, 0, 1}, {1, 0, x}}};
    auto c = table[std::size_t(sector % 6)];
    for (auto& v : c)
        v = 0.25 + 0.75 * v;
    return c;
}

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); }

} // namespace

RgbImage coverageImage(const lut::Lut& lut)
{
    RgbImage image(lut.grid.width, lut.grid.height);
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            std::array<double, 3> mix{};
            for (int slot = 0; slot < lut.k; ++slot) {
                const auto c = lut.at(u, v, slot);
                if (c.empty())
                    continue;
                const auto colour = cameraColour(c.camera);
                for (std::size_t i = 0; i < 3; ++i)
                    mix[i] += c.weightValue() * colour[i];
            }
            auto* px = image.at(u, v);
            for (std::size_t i = 0; i < 3; ++i)
                px[i] = toByte(mix[i]);
        }
    return image;
}

RgbImage seamsImage(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap)
{
    static constexpr std::array<std::array<std::uint8_t, 3>, 6> kCounts{
        {{0, 0, 0}, {30, 60, 200}, {40, 170, 60}, {230, 210, 40}, {240, 130, 30}, {220, 30, 30}}};
    RgbImage image(lut.grid.width, lut.grid.height);
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            const std::size_t pixel = std::size_t(v) * std::size_t(lut.grid.width) + std::size_t(u);
            const auto count = std::min<std::size_t>(overlap.empty() ? 0 : overlap[pixel], 5);
            const auto primary = lut.at(u, v, 0).camera;
            const bool seam = (u + 1 < lut.grid.width && lut.at(u + 1, v, 0).camera != primary) ||
                              (v + 1 < lut.grid.height && lut.at(u, v + 1, 0).camera != primary);
            auto* px = image.at(u, v);
            for (std::size_t i = 0; i < 3; ++i)
                px[i] = seam ? 255 : kCounts[count][i];
        }
    return image;
}

} // namespace camhead::tools
