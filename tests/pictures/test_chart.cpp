// Line charts: axes, tick labels, series drawn in their colours inside the plot area, log y.
#include "camhead/pictures/chart.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::countColour;

namespace {

constexpr Rgb kA{200, 30, 30}, kB{30, 30, 200};

Chart twoSeries()
{
    Chart chart;
    chart.title = "Two series";
    chart.xTitle = "x (s)";
    chart.yTitle = "y (m)";
    Series a{"rising", kA, {}}, b{"falling", kB, {}};
    for (int i = 0; i <= 20; ++i) {
        a.points.push_back({double(i), double(i) * 0.5});
        b.points.push_back({double(i), 10.0 - double(i) * 0.5});
    }
    chart.series = {a, b};
    return chart;
}

} // namespace

TEST_CASE("a line chart draws each series in its colour inside the plot area only", "[pictures][chart]")
{
    const Chart chart = twoSeries();
    const auto im = lineChart(chart);
    const Rect plot = plotArea(chart);
    REQUIRE(plot.w > 0);
    CHECK(im.width == chart.width);
    CHECK(im.height > chart.height); // the legend strip below
    CHECK(plot.x > 0);
    CHECK(plot.y > 0);
    CHECK(plot.x + plot.w < im.width);
    CHECK(plot.y + plot.h < chart.height);
    // Each series is a line across the plot: at least its width in pixels, all inside it.
    for (Rgb colour : {kA, kB}) {
        const int inside = countColour(im, colour, plot);
        CHECK(inside >= plot.w);
        const int legendSwatch = countColour(im, colour, {0, chart.height, im.width, im.height - chart.height});
        CHECK(legendSwatch > 0);
        CHECK(countColour(im, colour, {0, 0, im.width, im.height}) == inside + legendSwatch);
    }
    // The rising series starts at the bottom left and ends at the top right.
    CHECK(countColour(im, kA, {plot.x, plot.y + plot.h - 6, 6, 6}) > 0);
    CHECK(countColour(im, kA, {plot.x + plot.w - 6, plot.y, 6, 6}) > 0);
    CHECK(countColour(im, kA, {plot.x, plot.y, 6, 6}) == 0);
    // The axes' frame, and tick labels left of and below the plot.
    CHECK(countColour(im, kInk, {plot.x - 1, plot.y, 1, plot.h}) == plot.h);
    CHECK(countColour(im, kInk, {0, plot.y, plot.x - 4, plot.h}) > 50);
    CHECK(countColour(im, kInk, {plot.x, plot.y + plot.h + 2, plot.w, chart.height - plot.y - plot.h - 2}) > 50);
    camhead::pictures::test::keep(im, "chart.png");
}

TEST_CASE("a log-y chart spaces decades evenly and breaks lines at non-positive values", "[pictures][chart]")
{
    Chart chart;
    chart.logY = true;
    chart.yTitle = "exposure (µs)";
    chart.xTitle = "frame";
    Series s{"cam 0", kA, {}};
    for (int i = 0; i <= 30; ++i)
        s.points.push_back({double(i), std::pow(10.0, 2 + i / 10.0)}); // 100 .. 100000
    s.points[15].y = 0; // dropped: a gap
    chart.series = {s};
    const auto im = lineChart(chart);
    const Rect plot = plotArea(chart);
    // Straight on a log axis: the line at x = 1/3 of the plot is at 1/3 of its height.
    const int x = plot.x + (plot.w - 1) * 10 / 30;
    int top = -1;
    for (int y = plot.y; y < plot.y + plot.h && top < 0; ++y)
        if (pixel(im, x, y) == kA)
            top = y;
    REQUIRE(top >= 0);
    const double fraction = double(plot.y + plot.h - 1 - top) / (plot.h - 1);
    CHECK(fraction == Approx(1.0 / 3).margin(0.02));
    // The gap around frame 15.
    const int gap = plot.x + (plot.w - 1) * 15 / 30;
    CHECK(countColour(im, kA, {gap - 2, plot.y, 5, plot.h}) == 0);
    camhead::pictures::test::keep(im, "chart-log.png");
}

TEST_CASE("a chart without data still draws its axes and says so", "[pictures][chart]")
{
    Chart chart;
    chart.series = {Series{"empty", kA, {}}};
    chart.width = 300;
    chart.height = 200;
    const auto im = lineChart(chart);
    CHECK(im.width == 300);
    CHECK(countColour(im, kA, plotArea(chart)) == 0);
    CHECK(countColour(im, kInk, plotArea(chart)) > 0); // "no data"
}
