// Coverage and seam maps of a LUT, plain and with their legends.
#pragma once

#include "camhead/image/image.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/pictures/draw.hpp"

#include <cstdint>
#include <vector>

namespace camhead::pictures {

// Camera `index`'s colour in the coverage map: distinct hues around the colour wheel,
// golden-angle spaced so that neighbouring indices differ.
Rgb cameraColour(int index);

// The colour of a pixel seen by `count` cameras in the seam map (5 and more share one),
// and of a seam.
Rgb overlapColour(int count);
inline constexpr Rgb kSeamColour = kWhite;

// Each pixel in the colours of the cameras that contribute to it, mixed by their
// weights (like the thesis's Fig. 3.5); black where nothing does. grid.width x grid.height RGB.
image::Image8 coverageImage(const lut::Lut& lut);

// How many cameras see each pixel (overlap: one count per pixel, row-major, as the
// builder's BuildStats::overlap; empty = 0 everywhere) in overlapColour, with the
// boundaries where the strongest camera changes drawn in kSeamColour: the seams.
image::Image8 seamsImage(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap);

// The same maps with a title and a legend strip below: a swatch per camera
// ("cam N" and its id), or one per overlap class ("0" .. "4", "5+") and "seam".
image::Image8 annotatedCoverage(const lut::Lut& lut);
image::Image8 annotatedSeams(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap);

} // namespace camhead::pictures
