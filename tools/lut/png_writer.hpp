// Encodes an 8-bit RGB image as PNG bytes (libpng).
#pragma once

#include "camhead/hal/result.hpp"

#include <cstdint>
#include <vector>

namespace camhead::tools {

struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> pixels; // width * height * 3, row-major

    RgbImage(int w, int h) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h) * 3, 0) {}
    std::uint8_t* at(int x, int y) { return pixels.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3; }
};

Result<std::vector<std::uint8_t>> encodePng(const RgbImage& image);

} // namespace camhead::tools
