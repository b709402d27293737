// Colour bars, categorical legends and titles in strips added to pictures.
#include "camhead/pictures/legend.hpp"

#include "camhead/pictures/font.hpp"
#include "camhead/pictures/ticks.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace camhead::pictures {

namespace {

int resolvedScale(int scale, int width) { return scale > 0 ? scale : textScaleFor(width); }

image::Image8 below(const image::Image8& picture, const image::Image8& strip)
{
    const std::array<image::Image8, 2> parts{toRgb(picture), strip};
    return stackVertically(parts);
}

struct TickMark {
    double value;
    std::string label;
};

// The nice ticks of [min, max] plus both ends, minus nice ticks whose labels would
// touch an end's label.
std::vector<TickMark> barTicks(double min, double max, int barWidth, int scale)
{
    const int target = std::clamp(barWidth / (70 * scale), 2, 10);
    const auto nice = linearTicks(min, max, target);
    const double step = nice.size() > 1 ? nice[1] - nice[0] : std::abs(max - min);
    std::vector<TickMark> ticks{{min, tickLabel(min, step / 10)}};
    const TickMark last{max, tickLabel(max, step / 10)};
    const double pxPerUnit = max > min ? barWidth / (max - min) : 0;
    auto clear = [&](const TickMark& a, double value, const std::string& label) {
        const double gap = std::abs(a.value - value) * pxPerUnit;
        return gap > (textWidth(a.label, scale) + textWidth(label, scale)) / 2.0 + 6 * scale;
    };
    for (double v : nice) {
        const std::string label = tickLabel(v, step);
        if (clear(ticks.front(), v, label) && clear(last, v, label))
            ticks.push_back({v, label});
    }
    if (max > min)
        ticks.push_back(last);
    return ticks;
}

} // namespace

Rgb rampColour(std::span<const Rgb> ramp, double t)
{
    if (ramp.empty())
        return kBlack;
    if (ramp.size() == 1 || !std::isfinite(t))
        return ramp.front();
    const double at = std::clamp(t, 0.0, 1.0) * double(ramp.size() - 1);
    const auto i = std::min(std::size_t(at), ramp.size() - 2);
    const double f = at - double(i);
    auto mix = [f](std::uint8_t a, std::uint8_t b) {
        return static_cast<std::uint8_t>(std::lround(a + (b - a) * f));
    };
    return {mix(ramp[i].r, ramp[i + 1].r), mix(ramp[i].g, ramp[i + 1].g), mix(ramp[i].b, ramp[i + 1].b)};
}

void drawSwatch(image::Image8& im, int x, int y, int size, Rgb colour)
{
    fillRect(im, x, y, size, size, colour);
    strokeRect(im, x, y, size, size, kOutline);
}

image::Image8 colourBarStrip(const ColourBar& bar, int width, int scale)
{
    const int s = std::max(scale, 1), pad = 6 * s, gap = 6 * s;
    const int barH = 12 * s, tickLen = 4 * s;
    const int labelW = bar.label.empty() ? 0 : textWidth(bar.label, s) + gap;
    const int unitW = bar.unit.empty() ? 0 : textWidth(bar.unit, s) + gap;
    // Room on both ends for half of an end label.
    const int endRoom = std::max(textWidth(tickLabel(bar.min, 0.01), s), textWidth(tickLabel(bar.max, 0.01), s)) / 2;
    const int barW = std::clamp(width - 2 * pad - labelW - unitW - 2 * endRoom, 80 * s, 600 * s);
    const int barX = pad + labelW + endRoom;
    const int stripW = std::max(width, barX + barW + endRoom + unitW + pad);
    const int stripH = pad + barH + tickLen + 2 * s + kGlyphHeight * s + pad;
    image::Image8 strip = canvas(stripW, stripH);
    const int barY = pad;
    for (int x = 0; x < barW; ++x)
        fillRect(strip, barX + x, barY, 1, barH, rampColour(bar.ramp, barW > 1 ? double(x) / (barW - 1) : 0.0));
    strokeRect(strip, barX - 1, barY - 1, barW + 2, barH + 2, kOutline);
    const int textY = barY + (barH - kGlyphAscent * s) / 2;
    if (!bar.label.empty())
        drawText(strip, pad, textY, bar.label, kInk, s);
    if (!bar.unit.empty())
        drawText(strip, barX + barW + endRoom + gap, textY, bar.unit, kInk, s);
    for (const auto& tick : barTicks(bar.min, bar.max, barW, s)) {
        const double t = bar.max > bar.min ? (tick.value - bar.min) / (bar.max - bar.min) : 0.0;
        const int x = barX + int(std::lround(t * (barW - 1)));
        fillRect(strip, x - (s - 1) / 2, barY + barH + 1, s, tickLen, kInk);
        const int w = textWidth(tick.label, s);
        drawText(strip, std::clamp(x - w / 2, 0, stripW - w), barY + barH + tickLen + 2 * s, tick.label, kInk, s);
    }
    return strip;
}

image::Image8 legendStrip(std::span<const LegendEntry> entries, int width, int scale, std::string_view heading)
{
    const int s = std::max(scale, 1), pad = 6 * s;
    const int swatch = kGlyphAscent * s + 2 * s, rowH = std::max(swatch, kGlyphHeight * s) + 5 * s;
    // The widest single item decides the least width.
    int widest = heading.empty() ? 0 : textWidth(heading, s);
    for (const auto& e : entries)
        widest = std::max(widest, swatch + 4 * s + textWidth(e.label, s));
    const int stripW = std::max(width, widest + 2 * pad);
    // Lay out once to count rows, then draw.
    struct Placed {
        int x, y;
        const LegendEntry* entry;
    };
    std::vector<Placed> placed;
    int x = pad, y = pad;
    if (!heading.empty())
        x += textWidth(heading, s) + 8 * s;
    for (const auto& e : entries) {
        const int w = swatch + 4 * s + textWidth(e.label, s);
        if (x > pad && x + w > stripW - pad) {
            x = pad;
            y += rowH;
        }
        placed.push_back({x, y, &e});
        x += w + 14 * s;
    }
    image::Image8 strip = canvas(stripW, y + rowH - 5 * s + pad);
    const int textDy = (swatch - kGlyphAscent * s) / 2;
    if (!heading.empty())
        drawText(strip, pad, pad + textDy, heading, kInk, s);
    for (const auto& p : placed) {
        drawSwatch(strip, p.x, p.y, swatch, p.entry->colour);
        drawText(strip, p.x + swatch + 4 * s, p.y + textDy, p.entry->label, kInk, s);
    }
    return strip;
}

image::Image8 titleStrip(std::string_view title, int width, int scale)
{
    // One size up from the labels when it fits, wrapped at spaces when not even that does.
    int s = std::max(scale, 1) + 1;
    if (textWidth(title, s) + 8 * s > width)
        --s;
    const int pad = 4 * s;
    const std::string lines = wrapText(title, width - 2 * pad, s);
    image::Image8 strip = canvas(std::max(width, textWidth(lines, s) + 2 * pad), textHeight(lines, s) + 2 * pad - 2 * s);
    drawText(strip, pad, pad, lines, kInk, s);
    return strip;
}

image::Image8 withColourBar(const image::Image8& picture, const ColourBar& bar, int scale)
{
    return below(picture, colourBarStrip(bar, picture.width, resolvedScale(scale, picture.width)));
}

image::Image8 withLegend(const image::Image8& picture, std::span<const LegendEntry> entries,
                         std::string_view heading, int scale)
{
    return below(picture, legendStrip(entries, picture.width, resolvedScale(scale, picture.width), heading));
}

image::Image8 withTitle(const image::Image8& picture, std::string_view title, int scale)
{
    const std::array<image::Image8, 2> parts{
        titleStrip(title, picture.width, resolvedScale(scale, picture.width)), toRgb(picture)};
    return stackVertically(parts);
}

} // namespace camhead::pictures
