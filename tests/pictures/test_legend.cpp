// Legends: strips grow the picture, the picture stays pixel-identical, bars and swatches
// carry their colours, ticks are nice.
#include "camhead/pictures/font.hpp"
#include "camhead/pictures/legend.hpp"
#include "camhead/pictures/ticks.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::containsAt;
using camhead::pictures::test::countColour;

namespace {

// A picture with structure in every pixel, so a shifted copy would not match.
image::Image8 gradient(int w, int h, int channels = 3)
{
    image::Image8 im{w, h, channels, {}};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < channels; ++c)
                im.samples.push_back(std::uint8_t((x * 7 + y * 13 + c * 50) % 256));
    return im;
}

} // namespace

TEST_CASE("a colour bar strip goes below the picture, which stays pixel-identical", "[pictures][legend]")
{
    const auto picture = gradient(300, 120);
    const ColourBar bar{{kBlack, kWhite}, 0, 3.7, "|flow|", "px/frame"};
    const auto out = withColourBar(picture, bar);
    CHECK(out.channels == 3);
    CHECK(out.width == picture.width);
    CHECK(out.height > picture.height + textHeight("0"));
    CHECK(containsAt(out, picture, 0, 0));
    // The bar runs from black to white in the strip: both ends and a mid grey are there.
    const Rect strip{0, picture.height, out.width, out.height - picture.height};
    CHECK(countColour(out, kBlack, strip) > 0);
    CHECK(countColour(out, rampColour(bar.ramp, 0.5), strip) > 0);
    CHECK(countColour(out, kInk, strip) > 0); // the labels
    camhead::pictures::test::keep(out, "colour-bar.png");
}

TEST_CASE("a grey picture keeps its values in all three channels", "[pictures][legend]")
{
    const auto grey = gradient(64, 40, 1);
    const auto out = withColourBar(grey, {{kBlack, kWhite}, 0, 10, "", "px/frame"});
    CHECK(out.width > grey.width); // the bar needs more room than 64 pixels: the strip widens the image
    CHECK(containsAt(out, grey, 0, 0));
    // The widened part beside the picture is white.
    CHECK(countColour(out, kWhite, {grey.width, 0, out.width - grey.width, grey.height}) ==
          (out.width - grey.width) * grey.height);
}

TEST_CASE("a categorical legend has each swatch colour, wraps, and a title goes above", "[pictures][legend]")
{
    const auto picture = gradient(200, 80);
    std::vector<LegendEntry> entries;
    for (int i = 0; i < 9; ++i)
        entries.push_back({Rgb{std::uint8_t(20 * i + 5), 200, std::uint8_t(250 - 20 * i)}, "entry " + std::to_string(i)});
    const auto out = withLegend(picture, entries, "kinds:");
    CHECK(containsAt(out, picture, 0, 0));
    const Rect strip{0, picture.height, out.width, out.height - picture.height};
    for (const auto& e : entries) {
        INFO(e.label);
        CHECK(countColour(out, e.colour, strip) >= 25);
    }
    // Nine entries do not fit one row of 200 pixels.
    CHECK(strip.h > 3 * textHeight("x"));

    const auto titled = withTitle(out, "A title");
    CHECK(titled.height > out.height);
    CHECK(containsAt(titled, out, 0, titled.height - out.height));
    camhead::pictures::test::keep(titled, "legend.png");
}

TEST_CASE("ticks are 1, 2 or 5 times a power of ten and their labels are short", "[pictures][ticks]")
{
    CHECK(linearTicks(0, 10, 5) == std::vector<double>{0, 2, 4, 6, 8, 10});
    CHECK(linearTicks(0, 3.7, 4) == std::vector<double>{0, 1, 2, 3});
    CHECK(linearTicks(-0.3, 0.3, 6) == std::vector<double>{-0.3, -0.2, -0.1, 0, 0.1, 0.2, 0.3});
    CHECK(linearTicks(5, 5) == std::vector<double>{5});
    CHECK(logTicks(100, 100000) == std::vector<double>{100, 1000, 10000, 100000});
    CHECK(logTicks(10, 100) == std::vector<double>{10, 20, 50, 100});
    CHECK(tickLabel(0.25, 0.25) == "0.25");
    CHECK(tickLabel(10, 5) == "10");
    CHECK(tickLabel(-0.0, 1) == "0");
    CHECK(tickLabel(0.1 + 0.2, 0.1) == "0.3");
    CHECK(tickLabel(2.5e7, 1e6) == "2.5e+07");
}
