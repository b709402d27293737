// Line charts: named series of (x, y) points on x and y axes with ticks, numeric labels,
// axis titles (with their units), grid lines, an optional logarithmic y axis, a title
// and a legend strip below.
#pragma once

#include "camhead/pictures/draw.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace camhead::pictures {

struct Point {
    double x = 0, y = 0;
};

struct Series {
    std::string name; // the legend's label
    Rgb colour;
    std::vector<Point> points; // joined in order; a non-finite point (or y <= 0 on a log axis) breaks the line
};

struct Chart {
    std::string title;
    std::string xTitle; // e.g. "frame", "pixel value (0-255)"
    std::string yTitle; // e.g. "exposure (µs)"
    std::vector<Series> series;
    bool logY = false;
    bool legend = true; // the series' names in a strip below the axes
    int width = 900;    // the axes' image; the legend strip adds to the height
    int height = 480;
    int scale = 0; // text scale, 0 = textScaleFor(width)
    int plotLeft = 0; // the plot area starts at least this far from the left (aligns stacked charts)
    // Axis ranges; unset: the data's (y rounded out to ticks; log: to whole decades).
    std::optional<double> xMin, xMax, yMin, yMax;
};

// A palette of ten distinct colours that read on white, repeating.
Rgb seriesColour(std::size_t index);

image::Image8 lineChart(const Chart& chart);

// The plot area (inside the axes) of lineChart(chart), in its pixels.
Rect plotArea(const Chart& chart);

} // namespace camhead::pictures
