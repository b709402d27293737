// Flow pictures with keys: the colour wheel's disc shows hues all around, the magnitude's
// bar runs 0..max, the flow pictures themselves are unchanged above their keys.
#include "camhead/flow/flow_viz.hpp"
#include "camhead/pictures/flow_pictures.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::containsAt;
using camhead::pictures::test::countColour;

namespace {

// A rotating field: flow along circles around the centre, growing outward.
flow::FlowField vortex(int w, int h)
{
    flow::FlowField f;
    f.u = flow::Plane<float>(w, h);
    f.v = flow::Plane<float>(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float dx = float(x - w / 2) / float(w), dy = float(y - h / 2) / float(h);
            f.u.at(x, y) = -dy * 8.0f;
            f.v.at(x, y) = dx * 8.0f;
        }
    return f;
}

// Hue sector (0..5, 60 degrees each) of a saturated colour, -1 for greys.
int hueSector(Rgb c)
{
    const int hi = std::max({c.r, c.g, c.b}), lo = std::min({c.r, c.g, c.b});
    if (hi - lo < 80)
        return -1;
    double h;
    if (hi == c.r)
        h = std::fmod((double(c.g) - c.b) / (hi - lo) + 6, 6);
    else if (hi == c.g)
        h = (double(c.b) - c.r) / (hi - lo) + 2;
    else
        h = (double(c.r) - c.g) / (hi - lo) + 4;
    return std::min(int(h), 5);
}

} // namespace

TEST_CASE("the annotated colour wheel keeps the picture and adds a disc with hues all around", "[pictures][flow]")
{
    const auto field = vortex(320, 160);
    const auto picture = flow::colourWheel(field);
    const auto out = annotatedColourWheel(field);
    CHECK(containsAt(out, picture, 0, 0));
    CHECK(out.height > picture.height + 40);
    const Rect key{0, picture.height, out.width, out.height - picture.height};
    std::set<int> sectors;
    for (int y = key.y; y < key.y + key.h; ++y)
        for (int x = 0; x < out.width; ++x)
            sectors.insert(hueSector(pixel(out, x, y)));
    sectors.erase(-1);
    CHECK(sectors.size() == 6);
    CHECK(countColour(out, kInk, key) > 100); // the "max N px/frame" text
    // An explicit maximum is the one used: the picture equals colourWheel's with it.
    CHECK(containsAt(annotatedColourWheel(field, 10.0f), flow::colourWheel(field, 10.0f), 0, 0));
    camhead::pictures::test::keep(out, "flow-wheel.png");
}

TEST_CASE("the key's disc is drawn by the same mapping: a flow to the right has the disc's right colour", "[pictures][flow]")
{
    // A uniform field flowing right at the maximum: every pixel is the disc's rightmost colour.
    flow::FlowField right;
    right.u = flow::Plane<float>(64, 32, 2.0f);
    right.v = flow::Plane<float>(64, 32, 0.0f);
    const auto out = annotatedColourWheel(right, 2.0f);
    const Rgb expected = pixel(flow::colourWheel(right, 2.0f), 0, 0);
    // Somewhere in the key, near the disc's right edge, that colour (within rounding) appears.
    int close = 0;
    for (int y = 32; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            const Rgb c = pixel(out, x, y);
            close += std::abs(c.r - expected.r) + std::abs(c.g - expected.g) + std::abs(c.b - expected.b) < 30;
        }
    CHECK(close > 0);
}

TEST_CASE("the annotated magnitude has a 0..max px/frame bar under the unchanged picture", "[pictures][flow]")
{
    const auto field = vortex(320, 160);
    const auto picture = flow::magnitudeImage(field);
    const auto out = annotatedMagnitude(field);
    CHECK(out.channels == 3);
    CHECK(containsAt(out, picture, 0, 0));
    const Rect bar{0, picture.height, out.width, out.height - picture.height};
    CHECK(countColour(out, Rgb{128, 128, 128}, bar) > 0);
    CHECK(countColour(out, kBlack, bar) > 0);
    CHECK(countColour(out, kInk, bar) > 100);
    CHECK(largestFlowMagnitude(field) == Approx(std::hypot(4.0f, 4.0f)).epsilon(0.02));
    camhead::pictures::test::keep(out, "flow-magnitude.png");
}
