// Coverage and seam maps of a LUT, as images.
#pragma once

#include "camhead/lut/lut.hpp"
#include "png_writer.hpp"

#include <cstdint>
#include <vector>

namespace camhead::tools {

// Each pixel in the colours of the cameras that contribute to it, mixed by
// their weights (like the thesis's Fig. 3.5); black where nothing does.
RgbImage coverageImage(const lut::Lut& lut);

// How many cameras see each pixel (0 black, 1 blue, 2 green, 3 yellow,
// 4 orange, 5+ red), with the boundaries where the strongest camera changes
// drawn in white: the seams.
RgbImage seamsImage(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap);

} // namespace camhead::tools
