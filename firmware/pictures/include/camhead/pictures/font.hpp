// A built-in 5x7 bitmap font (with two rows of descenders) for labels drawn into images.
//
// Printable ASCII 32..126 in both cases, plus the UTF-8 "°" (U+00B0) and "µ" (U+00B5);
// any other byte draws as '?'. A glyph cell is kGlyphAdvance x kGlyphHeight pixels at
// scale 1 (every pixel becomes a scale x scale square); '\n' starts a new line.
#pragma once

#include "camhead/pictures/draw.hpp"

#include <string>
#include <string_view>

namespace camhead::pictures {

inline constexpr int kGlyphWidth = 5;   // inked columns
inline constexpr int kGlyphAdvance = 6; // one column of space after each glyph
inline constexpr int kGlyphAscent = 7;  // capitals and digits
inline constexpr int kGlyphHeight = 9;  // with descenders (g, j, p, q, y, ',', ';')
inline constexpr int kLineAdvance = 11;

// Width and height in pixels of `text` drawn at `scale`: the widest line's glyphs
// (without the trailing space column) and lines * kLineAdvance minus the last line's gap.
int textWidth(std::string_view text, int scale = 1);
int textHeight(std::string_view text, int scale = 1);

// `text` with line breaks put at spaces so that each line is at most maxWidth pixels
// wide at `scale` (a single word longer than that keeps its own line).
std::string wrapText(std::string_view text, int maxWidth, int scale = 1);

// Draws `text` with its top-left corner at (x, y), clipped to the image.
void drawText(image::Image8& im, int x, int y, std::string_view text, Rgb colour, int scale = 1);

// The same text turned 90 degrees counter-clockwise (reading bottom to top), its
// bounding box's top-left corner at (x, y): textHeight wide and textWidth tall.
void drawTextUp(image::Image8& im, int x, int y, std::string_view text, Rgb colour, int scale = 1);

} // namespace camhead::pictures
