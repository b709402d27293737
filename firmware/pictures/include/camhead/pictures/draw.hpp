// Drawing on 8-bit RGB images (image::Image8, channels = 3): colours, rectangles, lines,
// copying one image into another and stacking images into one.
#pragma once

#include "camhead/image/image.hpp"

#include <cstdint>
#include <span>

namespace camhead::pictures {

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const Rgb&, const Rgb&) = default;
};

inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kInk{30, 30, 30};        // text and axes
inline constexpr Rgb kGrid{225, 225, 225};    // chart grid lines
inline constexpr Rgb kOutline{90, 90, 90};    // swatch borders

// A width x height RGB image filled with `fill`.
image::Image8 canvas(int width, int height, Rgb fill = kWhite);

// The pixel at (x, y) of a 3-channel image (no bounds check), and a bounds-checked setter.
Rgb pixel(const image::Image8& im, int x, int y);
void setPixel(image::Image8& im, int x, int y, Rgb colour);

// [x, x + w) x [y, y + h), clipped to the image.
void fillRect(image::Image8& im, int x, int y, int w, int h, Rgb colour);
// A one-pixel-wide outline of the same rectangle.
void strokeRect(image::Image8& im, int x, int y, int w, int h, Rgb colour);

// A straight line from (x0, y0) to (x1, y1), `thickness` pixels wide (a square brush),
// clipped to the image and, when clip.w > 0, to the rectangle clip.
struct Rect {
    int x = 0, y = 0, w = 0, h = 0;
    bool contains(int px, int py) const { return px >= x && px < x + w && py >= y && py < y + h; }
};
void drawLine(image::Image8& im, double x0, double y0, double x1, double y1, Rgb colour,
              int thickness = 1, Rect clip = {});

// A grey (1 channel) or RGB image as RGB: each grey sample copied to all three.
image::Image8 toRgb(const image::Image8& im);

// Copies `src` (grey or RGB) into `dst` with its top-left corner at (x, y), clipped.
void blit(image::Image8& dst, const image::Image8& src, int x, int y);

// The images one below the other, left-aligned, on `fill`: as wide as the widest.
image::Image8 stackVertically(std::span<const image::Image8> parts, Rgb fill = kWhite);

// The automatic text scale for a picture `width` pixels wide: 1 up to 799, 2 up to 2399, then 3.
int textScaleFor(int width);

} // namespace camhead::pictures
