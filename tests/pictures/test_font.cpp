// The bitmap font: glyphs differ, measured extents match what is drawn, scale, clipping.
#include "camhead/pictures/font.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

#include <set>
#include <string>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::countColour;
using camhead::pictures::test::whole;

namespace {

constexpr Rgb kRed{255, 0, 0};

struct Extent {
    int inked = 0, x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
};

// Inked pixels and their bounding box (inclusive).
Extent extent(const image::Image8& im, Rgb colour)
{
    Extent e;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x)
            if (pixel(im, x, y) == colour) {
                ++e.inked;
                e.x0 = std::min(e.x0, x), e.y0 = std::min(e.y0, y);
                e.x1 = std::max(e.x1, x), e.y1 = std::max(e.y1, y);
            }
    return e;
}

image::Image8 rendered(const std::string& text, int scale = 1, int at = 4)
{
    image::Image8 im = canvas(textWidth(text, scale) + 2 * at, textHeight(text, scale) + 2 * at);
    drawText(im, at, at, text, kRed, scale);
    return im;
}

// The glyph's pixels as a string of 0/1 (its 5 x 9 cell).
std::string bits(char c)
{
    const image::Image8 im = rendered(std::string(1, c), 1, 0);
    std::string out;
    for (int y = 0; y < kGlyphHeight; ++y)
        for (int x = 0; x < kGlyphWidth; ++x)
            out += pixel(im, x, y) == kRed ? '1' : '0';
    return out;
}

} // namespace

TEST_CASE("every printable ASCII glyph but the space is inked, and no two are alike", "[pictures][font]")
{
    CHECK(bits(' ').find('1') == std::string::npos);
    std::set<std::string> seen;
    for (char c = '!'; c <= '~'; ++c) {
        INFO("glyph '" << c << "'");
        const std::string b = bits(c);
        CHECK(b.find('1') != std::string::npos);
        CHECK(seen.insert(b).second);
    }
}

TEST_CASE("'0' and '1' draw different pixels; capitals, lower case and digits reach their rows", "[pictures][font]")
{
    const Extent zero = extent(rendered("0"), kRed), one = extent(rendered("1"), kRed);
    CHECK(zero.inked != one.inked);
    CHECK(zero.x1 - zero.x0 == 4); // full width
    CHECK(one.x1 - one.x0 == 2);   // the narrow 1
    CHECK(zero.y1 - zero.y0 == kGlyphAscent - 1);
    // x-height letters start lower than capitals; descenders reach below the baseline.
    CHECK(extent(rendered("a"), kRed).y0 > extent(rendered("A"), kRed).y0);
    CHECK(extent(rendered("g"), kRed).y1 == 4 + kGlyphHeight - 1);
    CHECK(extent(rendered("H"), kRed).y1 == 4 + kGlyphAscent - 1);
    CHECK(bits('a') != bits('A'));
}

TEST_CASE("textWidth and textHeight match the drawn extent at scales 1 and 2", "[pictures][font]")
{
    for (int scale : {1, 2, 3}) {
        for (const std::string text : {"0123456789", "px/frame", "MW", "gain x", "-12.5%"}) {
            INFO(text << " at scale " << scale);
            const Extent e = extent(rendered(text, scale), kRed);
            // Every one of these texts has ink in its first and last column.
            CHECK(e.x0 == 4);
            CHECK(e.x1 - e.x0 + 1 == textWidth(text, scale));
            CHECK(e.y1 < 4 + textHeight(text, scale));
        }
        CHECK(textWidth("ab", scale) == (2 * kGlyphAdvance - 1) * scale);
        CHECK(textHeight("a\nb", scale) == (kLineAdvance + kGlyphHeight) * scale);
    }
    CHECK(textWidth("") == 0);
    CHECK(textWidth("abc\nabcdef\nx") == textWidth("abcdef"));
    // Scale 2 is scale 1 with every pixel doubled.
    CHECK(extent(rendered("8", 2), kRed).inked == 4 * extent(rendered("8", 1), kRed).inked);
}

TEST_CASE("the UTF-8 degree and micro signs have glyphs; other characters draw one '?'", "[pictures][font]")
{
    CHECK(textWidth("µs") == textWidth("xs"));
    CHECK(textWidth("90°") == textWidth("900"));
    CHECK(extent(rendered("µ"), kRed).inked != extent(rendered("?"), kRed).inked);
    CHECK(extent(rendered("\xE2\x82\xAC"), kRed).inked == extent(rendered("?"), kRed).inked); // the euro sign
    CHECK(textWidth("\xE2\x82\xAC") == textWidth("?"));
}

TEST_CASE("text is clipped at the image's edges and turned text reads upwards", "[pictures][font]")
{
    image::Image8 small = canvas(8, 6);
    drawText(small, -3, -2, "WWW", kRed, 2); // must not write outside
    CHECK(countColour(small, kRed, whole(small)) > 0);

    const std::string text = "gain";
    image::Image8 up = canvas(textHeight(text) + 2, textWidth(text) + 2);
    drawTextUp(up, 1, 1, text, kRed);
    const Extent e = extent(up, kRed);
    CHECK(e.y1 - e.y0 + 1 == textWidth(text));
    CHECK(e.inked == extent(rendered(text), kRed).inked);
    // The 'g' comes first, at the bottom: its descender is at the turned box's right;
    // the other letters have none.
    CHECK(countColour(up, kRed, {1 + kGlyphAscent, up.height - 1 - kGlyphWidth, 2, kGlyphWidth}) > 0);
    CHECK(countColour(up, kRed, {1 + kGlyphAscent, 1, 2, kGlyphWidth}) == 0);
}

TEST_CASE("a sample sheet of the font", "[pictures][font]")
{
    const std::string sheet = " !\"#$%&'()*+,-./0123456789:;<=>?\n@ABCDEFGHIJKLMNOPQRSTUVWXYZ[\\]^_\n"
                              "`abcdefghijklmnopqrstuvwxyz{|}~\n"
                              "exposure (µs) 12.5 px/frame -3 dB 90° gain (x) 5+";
    image::Image8 im = canvas(textWidth(sheet, 2) + 16, textHeight(sheet, 1) + textHeight(sheet, 2) + 24);
    drawText(im, 8, 8, sheet, kInk, 1);
    drawText(im, 8, 16 + textHeight(sheet, 1), sheet, kInk, 2);
    camhead::pictures::test::keep(im, "font.png");
}

TEST_CASE("wrapText breaks at spaces to fit a width", "[pictures][font]")
{
    const std::string text = "Coverage: cameras per pixel, mixed by blend weight";
    const std::string wrapped = wrapText(text, textWidth("Coverage: cameras per"), 1);
    CHECK(wrapped == "Coverage: cameras per\npixel, mixed by blend\nweight");
    CHECK(textWidth(wrapped) <= textWidth("Coverage: cameras per"));
    CHECK(wrapText(text, 10000) == text);
    CHECK(wrapText("averyveryverylongword x", 20) == "averyveryverylongword\nx");
    CHECK(wrapText("a\nb c", 10000) == "a\nb c");
}
