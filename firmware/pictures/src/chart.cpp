// Line charts.
#include "camhead/pictures/chart.hpp"

#include "camhead/pictures/font.hpp"
#include "camhead/pictures/legend.hpp"
#include "camhead/pictures/ticks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace camhead::pictures {

namespace {

bool usable(const Point& p, bool logY) { return std::isfinite(p.x) && std::isfinite(p.y) && (!logY || p.y > 0); }

struct Range {
    double lo = 0, hi = 1;
};

struct Layout {
    int scale = 1;
    Range x, y;
    std::vector<double> xTicks, yTicks;
    Rect plot;
    int titleHeight = 0;
};

Range dataRange(const Chart& chart, bool alongX)
{
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& series : chart.series)
        for (const auto& p : series.points)
            if (usable(p, chart.logY)) {
                lo = std::min(lo, alongX ? p.x : p.y);
                hi = std::max(hi, alongX ? p.x : p.y);
            }
    if (lo > hi) // no data
        return alongX || !chart.logY ? Range{0, 1} : Range{1, 10};
    return {lo, hi};
}

Range yRange(const Chart& chart, int target)
{
    Range r = dataRange(chart, false);
    if (chart.logY) {
        if (r.lo == r.hi)
            r = {r.lo / 2, r.hi * 2};
        if (std::log10(r.hi / r.lo) >= 1)
            r = {std::pow(10.0, std::floor(std::log10(r.lo) + 1e-9)), std::pow(10.0, std::ceil(std::log10(r.hi) - 1e-9))};
        else
            r = {r.lo / 1.1, r.hi * 1.1};
    } else {
        if (r.lo == r.hi)
            r = {r.lo - std::max(1.0, std::abs(r.lo) * 0.1), r.hi + std::max(1.0, std::abs(r.hi) * 0.1)};
        const auto ticks = linearTicks(r.lo, r.hi, target);
        if (ticks.size() > 1) {
            const double step = ticks[1] - ticks[0];
            r = {std::floor(r.lo / step + 1e-9) * step, std::ceil(r.hi / step - 1e-9) * step};
        }
    }
    if (chart.yMin)
        r.lo = *chart.yMin;
    if (chart.yMax)
        r.hi = *chart.yMax;
    if (chart.logY && !(r.lo > 0))
        r.lo = r.hi / 10;
    if (!(r.hi > r.lo))
        r.hi = chart.logY ? r.lo * 10 : r.lo + 1;
    return r;
}

double tickStep(const std::vector<double>& ticks) { return ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0; }

// The step that decides a log tick's decimals: its own order of magnitude.
double labelStep(double tick, const std::vector<double>& ticks, bool log)
{
    if (!log)
        return tickStep(ticks);
    return std::pow(10.0, std::floor(std::log10(std::abs(tick)) + 1e-9));
}

Layout layout(const Chart& chart)
{
    Layout l;
    l.scale = chart.scale > 0 ? chart.scale : textScaleFor(chart.width);
    const int s = l.scale, pad = 8 * s;
    l.x = dataRange(chart, true);
    if (chart.xMin)
        l.x.lo = *chart.xMin;
    if (chart.xMax)
        l.x.hi = *chart.xMax;
    if (!(l.x.hi > l.x.lo))
        l.x = {l.x.lo - 0.5, l.x.lo + 0.5};
    l.titleHeight = chart.title.empty() ? 0 : (kGlyphHeight * (s + 1) + 6 * s);
    const int top = l.titleHeight + pad;
    const int bottom = 4 * s + 3 * s + kGlyphHeight * s + (chart.xTitle.empty() ? 0 : 6 * s + kGlyphHeight * s) + pad;
    // As many ticks as fit the plot's height; the range rounded out to the same ticks.
    const int plotH = std::max(chart.height - top - bottom, 20 * s);
    const int yTarget = std::clamp(plotH / (45 * s), 2, 10);
    l.y = yRange(chart, yTarget);
    l.yTicks = chart.logY ? logTicks(l.y.lo, l.y.hi) : linearTicks(l.y.lo, l.y.hi, yTarget);
    int labelW = 0;
    for (double t : l.yTicks)
        labelW = std::max(labelW, textWidth(tickLabel(t, labelStep(t, l.yTicks, chart.logY)), s));
    const int left = std::max(chart.plotLeft, pad + (chart.yTitle.empty() ? 0 : kGlyphHeight * s + 6 * s) + labelW + 4 * s + 3 * s);
    const int right = pad + textWidth(tickLabel(l.x.hi, 1), s) / 2 + 2 * s;
    const int plotW = std::max(chart.width - left - right, 20 * s);
    l.xTicks = linearTicks(l.x.lo, l.x.hi, std::clamp(plotW / (90 * s), 2, 12));
    l.plot = {left, top, plotW, plotH};
    return l;
}

} // namespace

Rgb seriesColour(std::size_t index)
{
    static constexpr std::array<Rgb, 10> kPalette{{{31, 100, 180},
                                                   {230, 110, 10},
                                                   {40, 150, 40},
                                                   {210, 35, 40},
                                                   {140, 90, 190},
                                                   {140, 80, 60},
                                                   {220, 100, 180},
                                                   {100, 100, 100},
                                                   {170, 170, 20},
                                                   {20, 170, 190}}};
    return kPalette[index % kPalette.size()];
}

Rect plotArea(const Chart& chart) { return layout(chart).plot; }

image::Image8 lineChart(const Chart& chart)
{
    const Layout l = layout(chart);
    const int s = l.scale;
    const Rect& p = l.plot;
    image::Image8 im = canvas(std::max(chart.width, p.x + p.w + 8 * s), std::max(chart.height, p.y + p.h + 8 * s));
    auto toX = [&](double x) { return p.x + (x - l.x.lo) / (l.x.hi - l.x.lo) * (p.w - 1); };
    auto toY = [&](double y) {
        const double t = chart.logY ? std::log10(y / l.y.lo) / std::log10(l.y.hi / l.y.lo)
                                    : (y - l.y.lo) / (l.y.hi - l.y.lo);
        return p.y + (p.h - 1) * (1 - t);
    };

    if (!chart.title.empty()) { // one size up from the labels when it fits
        const int titleScale = textWidth(chart.title, s + 1) <= im.width - p.x - 8 * s ? s + 1 : s;
        drawText(im, std::min(p.x, std::max(0, im.width - 8 * s - textWidth(chart.title, titleScale))), 6 * s,
                 chart.title, kInk, titleScale);
    }
    // Grid, ticks and their labels.
    const int labelY = p.y + p.h + 4 * s + 3 * s;
    for (double t : l.xTicks) {
        const int x = int(std::lround(toX(t)));
        fillRect(im, x, p.y, 1, p.h, kGrid);
        fillRect(im, x - (s - 1) / 2, p.y + p.h, s, 4 * s, kInk);
        const std::string label = tickLabel(t, tickStep(l.xTicks));
        drawText(im, x - textWidth(label, s) / 2, labelY, label, kInk, s);
    }
    for (double t : l.yTicks) {
        const int y = int(std::lround(toY(t)));
        fillRect(im, p.x, y, p.w, 1, kGrid);
        fillRect(im, p.x - 4 * s, y - (s - 1) / 2, 4 * s, s, kInk);
        const std::string label = tickLabel(t, labelStep(t, l.yTicks, chart.logY));
        drawText(im, p.x - 4 * s - 3 * s - textWidth(label, s), y - kGlyphAscent * s / 2, label, kInk, s);
    }
    // Axis titles: x centred under the labels, y turned up, centred beside them.
    if (!chart.xTitle.empty())
        drawText(im, p.x + (p.w - textWidth(chart.xTitle, s)) / 2, labelY + kGlyphHeight * s + 6 * s,
                 chart.xTitle, kInk, s);
    if (!chart.yTitle.empty())
        drawTextUp(im, 8 * s, std::max(0, p.y + (p.h - textWidth(chart.yTitle, s)) / 2), chart.yTitle, kInk, s);
    // The series, clipped to the plot area, then the frame over their ends.
    const int thickness = s + 1;
    bool anyData = false;
    for (const auto& series : chart.series) {
        const auto& pts = series.points;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            if (!usable(pts[i], chart.logY))
                continue;
            anyData = true;
            const bool joinsPrevious = i > 0 && usable(pts[i - 1], chart.logY);
            const bool joinsNext = i + 1 < pts.size() && usable(pts[i + 1], chart.logY);
            if (joinsPrevious)
                drawLine(im, toX(pts[i - 1].x), toY(pts[i - 1].y), toX(pts[i].x), toY(pts[i].y), series.colour,
                         thickness, p);
            else if (!joinsNext) // a lone point: a dot
                drawLine(im, toX(pts[i].x), toY(pts[i].y), toX(pts[i].x), toY(pts[i].y), series.colour,
                         thickness + 2 * s, p);
        }
    }
    strokeRect(im, p.x - 1, p.y - 1, p.w + 2, p.h + 2, kInk);
    if (!anyData)
        drawText(im, p.x + (p.w - textWidth("no data", s)) / 2, p.y + p.h / 2, "no data", kInk, s);
    if (!chart.legend || chart.series.empty())
        return im;
    std::vector<LegendEntry> entries;
    for (const auto& series : chart.series)
        entries.push_back({series.colour, series.name});
    const std::array<image::Image8, 2> parts{im, legendStrip(entries, im.width, s)};
    return stackVertically(parts);
}

} // namespace camhead::pictures
