// Legends drawn into a strip added to a picture: a continuous colour bar with tick
// labels and a unit, a categorical legend (colour swatch + label) and a title line.
//
// The with* functions return the picture (as RGB) with the strip below it (the title
// above it); the picture's own pixels are copied unchanged. When the strip needs more
// width than the picture has, the result is wider and the picture's right side is
// padded with white. `scale` is the text scale, 0 = textScaleFor(picture.width).
#pragma once

#include "camhead/pictures/draw.hpp"

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace camhead::pictures {

struct ColourBar {
    std::vector<Rgb> ramp; // colours from min to max, evenly spaced, linearly interpolated
    double min = 0;
    double max = 1;
    std::string label; // before the bar, e.g. "|flow|" (may be empty)
    std::string unit;  // after the bar, e.g. "px/frame" (may be empty)
};

// The ramp's colour at t in [0, 1] (clamped); black for an empty ramp.
Rgb rampColour(std::span<const Rgb> ramp, double t);

struct LegendEntry {
    Rgb colour;
    std::string label;
};

// The strips on their own, at least `width` wide (wider when their content needs it).
image::Image8 colourBarStrip(const ColourBar& bar, int width, int scale);
// Entries left to right, wrapped into rows; `heading` (if any) first, e.g. "cameras:".
image::Image8 legendStrip(std::span<const LegendEntry> entries, int width, int scale,
                          std::string_view heading = {});
// One line of text at scale + 1.
image::Image8 titleStrip(std::string_view title, int width, int scale);

image::Image8 withColourBar(const image::Image8& picture, const ColourBar& bar, int scale = 0);
image::Image8 withLegend(const image::Image8& picture, std::span<const LegendEntry> entries,
                         std::string_view heading = {}, int scale = 0);
image::Image8 withTitle(const image::Image8& picture, std::string_view title, int scale = 0);

// A filled square `size` pixels wide with a kOutline border, top-left at (x, y).
void drawSwatch(image::Image8& im, int x, int y, int size, Rgb colour);

} // namespace camhead::pictures
