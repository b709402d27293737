// Multi-band blending, the fixed-point datapath of the stitcher's MB_CTRL path
// (fpga-bitstreams/panohead/multiband.md): each camera's contribution to the panorama is
// split into a Laplacian pyramid (LeGall 5/3 analysis lowpass, linear-interpolating 3-tap
// synthesis), its mask into a Gaussian pyramid (binomial 5-tap, never negative), the levels
// are blended as mask-weighted means over the cameras and the blended pyramid is collapsed.
// Integer arithmetic throughout (floor shifts, rounded divisions), so every implementation
// of the contract (this golden model, an RTL core) gives the same codes.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace camhead::kernels::multiband {

inline constexpr int kMinLevels = 1;
inline constexpr int kMaxLevels = 6;
inline constexpr std::int32_t kMaskOne = 16384; // u1.14

// A plane of `channels` interleaved signed samples.
struct Plane {
    int width = 0;
    int height = 0;
    int channels = 1;
    std::vector<std::int32_t> samples; // width * height * channels

    Plane() = default;
    Plane(int w, int h, int c) : width(w), height(h), channels(c), samples(std::size_t(w) * std::size_t(h) * std::size_t(c), 0) {}
    std::int32_t& at(int x, int y, int c) { return samples[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * std::size_t(channels) + std::size_t(c)]; }
    std::int32_t at(int x, int y, int c) const { return samples[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * std::size_t(channels) + std::size_t(c)]; }
};

// Analysis: lowpass [-1 2 6 2 -1] / 8 in x and y (whole-sample mirror at the edges), every
// second sample kept: ceil(w / 2) x ceil(h / 2); (sum + 32) >> 6, floor.
Plane reduce53(const Plane& in);
// Masks: binomial [1 4 6 4 1] / 16 in x and y, mirrored, every second sample; (sum + 128) >> 8.
Plane reduceBinomial(const Plane& in);
// Synthesis to width x height: samples at even positions copied, odd ones the mean of their
// two neighbours (the last sample repeated past the edge); (sum + 2) >> 2 over x and y, floor.
Plane expand(const Plane& in, int width, int height);

// Accumulates the cameras' pyramids and collapses the blend.
class Blender {
public:
    // Panorama size and the levels below full resolution (kMinLevels..kMaxLevels).
    Blender(int width, int height, int levels);

    // One camera: `rgb` its linear values (3 channels, >= 0; 0 where it does not contribute)
    // and `mask` its level-0 weight (kMaskOne where it holds the pixel's slot 0, else 0).
    void add(const Plane& rgb, const Plane& mask);

    // The blended values, width x height x 3, negative results clamped to 0 (valid until
    // the next add or reset).
    const Plane& result();

    // Forgets every camera added: the next frame, without reallocating.
    void reset();

    int levels() const { return levels_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    int width_, height_, levels_;
    std::vector<std::vector<std::int64_t>> num_; // per level: sum of mask x Laplacian, 3 channels
    std::vector<std::vector<std::int64_t>> den_; // per level: sum of masks
    std::vector<std::pair<int, int>> sizes_;
    // Scratch kept between cameras and frames (no allocation per camera): levels 1..L of the
    // current camera's Gaussian and mask pyramids (and the collapse in 0..L), an expanded
    // level, the filters' row buffer.
    std::vector<Plane> gauss_, masks_;
    Plane up_;
    std::vector<std::int64_t> rows_;
};

} // namespace camhead::kernels::multiband
