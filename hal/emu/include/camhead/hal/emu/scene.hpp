// The virtual scene the emulated sensors look at: an equirectangular radiance map.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace camhead::hal::emu {

struct Direction {
    double x = 1, y = 0, z = 0; // unit vector, world frame: x forward, z up
};

struct Radiance {
    float r = 0, g = 0, b = 0;
};

// Project convention: column u, row v of a W x H map looks along longitude
// phi = pi (1 - 2 (u + 0.5) / W) and latitude theta = pi/2 - pi (v + 0.5) / H,
// omega = (cos theta cos phi, cos theta sin phi, sin theta). Sampling is
// bilinear, wrapping in longitude and clamping at the poles.
class RadianceMap {
public:
    RadianceMap() = default;
    // `rgb` holds width * height * 3 radiance samples, row-major.
    RadianceMap(int width, int height, std::vector<float> rgb);

    int width() const { return width_; }
    int height() const { return height_; }
    bool empty() const { return width_ == 0; }

    // Radiance along a world direction (the scene turned by yaw()).
    Radiance sample(const Direction& direction) const;
    // Bilinear sample at continuous map coordinates of the unturned map
    // (centres at +0.5; wraps in u, clamps in v).
    Radiance sampleMap(double u, double v) const;

    // A scene turning about the world z axis (up): `yaw` returns the angle in
    // radians the world has turned by now, counter-clockwise seen from above
    // (every scene point's longitude phi grows by it). Unset: a static scene.
    void setYaw(std::function<double()> yaw) { yaw_ = std::move(yaw); }
    bool turning() const { return bool(yaw_); }
    double yaw() const { return yaw_ ? yaw_() : 0.0; }
    // How far the map moves in u for a turn of `yaw` radians: sampling at
    // u + yawToU(yaw) sees what the unturned map shows at u.
    double yawToU(double yaw) const;
    // Continuous map coordinates (u, v in pixels, centres at +0.5) of a direction.
    static void directionToMap(const Direction& direction, int width, int height, double& u,
                               double& v);
    static Direction mapToDirection(double u, double v, int width, int height);

private:
    Radiance texel(int u, int v) const;

    int width_ = 0;
    int height_ = 0;
    std::vector<float> rgb_;
    std::function<double()> yaw_;
};

} // namespace camhead::hal::emu
