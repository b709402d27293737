// Helpers of the pictures tests: counting colours in a region, and writing each test's
// picture to build/tests/pictures/ for a look.
#pragma once

#include "camhead/pictures/draw.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

namespace camhead::pictures::test {

// Pixels of `colour` in [x, x + w) x [y, y + h) of an RGB image.
inline int countColour(const image::Image8& im, Rgb colour, Rect r)
{
    int n = 0;
    for (int y = std::max(r.y, 0); y < std::min(r.y + r.h, im.height); ++y)
        for (int x = std::max(r.x, 0); x < std::min(r.x + r.w, im.width); ++x)
            n += pixel(im, x, y) == colour;
    return n;
}

inline Rect whole(const image::Image8& im) { return {0, 0, im.width, im.height}; }

// Whether `inner` appears unchanged in `outer` with its top-left corner at (x, y).
inline bool containsAt(const image::Image8& outer, const image::Image8& inner, int x, int y)
{
    const image::Image8 rgb = toRgb(inner);
    if (x + rgb.width > outer.width || y + rgb.height > outer.height)
        return false;
    for (int yy = 0; yy < rgb.height; ++yy)
        for (int xx = 0; xx < rgb.width; ++xx)
            if (!(pixel(outer, x + xx, y + yy) == pixel(rgb, xx, yy)))
                return false;
    return true;
}

inline void keep(const image::Image8& im, const std::string& name)
{
    const auto dir = std::filesystem::path(CAMHEAD_BINARY_DIR) / "tests" / "pictures";
    std::filesystem::create_directories(dir);
    REQUIRE(image::writePng(dir / name, im));
}

} // namespace camhead::pictures::test
