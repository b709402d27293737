// Bilinear sampling of an equirectangular radiance map in the project convention.
#include "camhead/hal/emu/scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace camhead::hal::emu {

RadianceMap::RadianceMap(int width, int height, std::vector<float> rgb)
    : width_(width), height_(height), rgb_(std::move(rgb))
{
}

void RadianceMap::directionToMap(const Direction& d, int width, int height, double& u, double& v)
{
    const double phi = std::atan2(d.y, d.x);
    const double theta = std::atan2(d.z, std::hypot(d.x, d.y));
    u = (1.0 - phi / std::numbers::pi) * width / 2.0;
    v = (std::numbers::pi / 2 - theta) / std::numbers::pi * height;
}

Direction RadianceMap::mapToDirection(double u, double v, int width, int height)
{
    const double phi = std::numbers::pi * (1.0 - 2.0 * u / width);
    const double theta = std::numbers::pi / 2 - std::numbers::pi * v / height;
    return {std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), std::sin(theta)};
}

Radiance RadianceMap::texel(int u, int v) const
{
    u %= width_;
    if (u < 0)
        u += width_;
    v = std::clamp(v, 0, height_ - 1);
    const float* p = &rgb_[(std::size_t(v) * width_ + u) * 3];
    return {p[0], p[1], p[2]};
}

double RadianceMap::yawToU(double yaw) const
{
    // u = (1 - phi / pi) W / 2: a point now at phi + yaw was at phi, i.e. the
    // direction at u sees the unturned map at u + yaw W / (2 pi).
    return yaw * width_ / (2.0 * std::numbers::pi);
}

Radiance RadianceMap::sample(const Direction& direction) const
{
    if (empty())
        return {};
    double u = 0, v = 0;
    directionToMap(direction, width_, height_, u, v);
    if (yaw_)
        u += yawToU(yaw_());
    return sampleMap(u, v);
}

Radiance RadianceMap::sampleMap(double u, double v) const
{
    if (empty())
        return {};
    // Texel centres sit at +0.5.
    const double x = u - 0.5, y = v - 0.5;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    Radiance a, b, c, d;
    if (x0 >= 0 && x0 + 1 < width_ && y0 >= 0 && y0 + 1 < height_) {
        // Inside the map: the four texels without wrapping or clamping.
        const float* p = &rgb_[(std::size_t(y0) * std::size_t(width_) + std::size_t(x0)) * 3];
        const float* q = p + std::size_t(width_) * 3;
        a = {p[0], p[1], p[2]};
        b = {p[3], p[4], p[5]};
        c = {q[0], q[1], q[2]};
        d = {q[3], q[4], q[5]};
    } else {
        a = texel(x0, y0);
        b = texel(x0 + 1, y0);
        c = texel(x0, y0 + 1);
        d = texel(x0 + 1, y0 + 1);
    }
    auto mix = [&](float pa, float pb, float pc, float pd) {
        return (pa * (1 - fx) + pb * fx) * (1 - fy) + (pc * (1 - fx) + pd * fx) * fy;
    };
    return {mix(a.r, b.r, c.r, d.r), mix(a.g, b.g, c.g, d.g), mix(a.b, b.b, c.b, d.b)};
}

} // namespace camhead::hal::emu
