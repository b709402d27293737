// Rendering shared by the emulated image sensors: scene to irradiance, shot/read noise, ADC.
#pragma once

#include "camhead/hal/emu/optics.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace camhead::hal::emu {

// One raw frame as a sensor sends it (Bayer RGGB or mono), in ADC codes.
struct RawFrame {
    int width = 0;
    int height = 0;
    bool bayer = true;
    std::uint64_t sequence = 0;
    double exposureUs = 0;
    double gain = 1; // analog x digital
    std::vector<std::uint16_t> pixels;
};

// The part-independent physics of an emulated sensor. A sensor model owns one,
// tells it what the lens sees (prepare) and renders each frame with its own
// register-derived exposure and gain (render).
class SensorRenderer {
public:
    // Exposure of one row, relative to the reference exposure at which scene
    // radiance 1.0 at unity gain reaches the white level.
    using RowExposure = std::function<double(int row)>;
    // A test pattern instead of the scene: the signal of pixel (x, y) as a
    // fraction of the full well (noise and gain still apply).
    using Pattern = std::function<double(int x, int y)>;

    // Rebuilds the per-pixel irradiance table when the optics, the scene or
    // the colour filter changed (both are static while streaming), and when
    // a turning scene (RadianceMap::turning) has turned since the last frame:
    // then from a table of each pixel's map coordinates, built once.
    void prepare(const SensorOptics& optics, const RadianceMap* scene, bool bayer);

    int width() const { return width_; }
    int height() const { return height_; }
    bool bayer() const { return bayer_; }

    // Signal -> electrons (+ shot and read noise, seeded by physics.seed and
    // `sequence`) -> DN = black + electrons * gain * (white - black) / full well,
    // rounded and clipped to [0, 2^adcBits - 1].
    void render(const SensorPhysics& physics, std::uint64_t sequence, const RowExposure& exposure,
                double gain, const Pattern* pattern, std::span<std::uint16_t> out) const;

    // Colour filter channel at (x, y): 0 R, 1 and 2 G, 3 B (RGGB), -1 mono.
    int channel(int x, int y) const { return bayer_ ? ((y & 1) << 1 | (x & 1)) : -1; }

private:
    void buildTable(const SensorOptics& optics, const RadianceMap* scene);
    void buildMapTable(const SensorOptics& optics, const RadianceMap& scene);
    void turnTable(const RadianceMap& scene, double yaw);

    int width_ = 0;
    int height_ = 0;
    bool bayer_ = true;
    // Per pixel: the scene value its colour filter sees times its vignetting.
    std::vector<float> irradiance_;
    const SensorOptics* tableOptics_ = nullptr;
    const RadianceMap* tableScene_ = nullptr;
    // Turning scenes: per pixel its ray's map coordinates and vignetting
    // (u < 0: no ray), and the yaw the irradiance table was built for.
    std::vector<float> mapU_, mapV_, vignetting_;
    // The optics' channelSensitivity, applied to the scene before the colour filter.
    std::array<float, 3> sensitivity_{1, 1, 1};
    double tableYaw_ = 0;
};

} // namespace camhead::hal::emu
