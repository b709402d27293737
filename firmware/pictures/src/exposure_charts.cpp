// Exposure/gain charts and the response-curve chart.
#include "camhead/pictures/exposure_charts.hpp"

#include "camhead/pictures/chart.hpp"
#include "camhead/pictures/ticks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace camhead::pictures {

image::Image8 exposureChart(std::span<const CameraExposure> cameras, int width)
{
    Chart exposure, gain;
    exposure.title = "Exposure per camera";
    exposure.yTitle = "exposure (µs)";
    gain.title = "Analogue gain per camera";
    gain.yTitle = "gain (x)";
    gain.xTitle = exposure.xTitle = "frame";
    exposure.width = gain.width = width;
    exposure.height = gain.height = width * 9 / 20;
    exposure.legend = false;
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    double firstFrame = lo, lastFrame = -lo;
    for (std::size_t i = 0; i < cameras.size(); ++i) {
        Series e{cameras[i].name, seriesColour(i), {}}, g{cameras[i].name, seriesColour(i), {}};
        for (const auto& sample : cameras[i].samples) {
            const auto frame = double(sample.frame);
            e.points.push_back({frame, sample.exposureUs});
            g.points.push_back({frame, sample.gain});
            if (sample.exposureUs > 0 && std::isfinite(sample.exposureUs)) {
                lo = std::min(lo, sample.exposureUs);
                hi = std::max(hi, sample.exposureUs);
            }
            firstFrame = std::min(firstFrame, frame);
            lastFrame = std::max(lastFrame, frame);
        }
        exposure.series.push_back(std::move(e));
        gain.series.push_back(std::move(g));
    }
    exposure.logY = hi > 0 && hi / lo > 20;
    if (firstFrame <= lastFrame) { // the same frame axis on both
        exposure.xMin = gain.xMin = firstFrame;
        exposure.xMax = gain.xMax = lastFrame;
    }
    if (!exposure.logY) // exposure and gain start at zero: a change reads at its true size
        exposure.yMin = 0;
    gain.yMin = 0;
    exposure.plotLeft = gain.plotLeft = std::max(plotArea(exposure).x, plotArea(gain).x);
    const std::array<image::Image8, 2> parts{lineChart(exposure), lineChart(gain)};
    return stackVertically(parts);
}

image::Image8 responseChart(const exposure::ResponseCurve& curve, int width, int height)
{
    static constexpr std::array<Rgb, 3> kChannels{{{210, 35, 40}, {40, 150, 40}, {31, 100, 180}}};
    static constexpr std::array<const char*, 3> kNames{"R", "G", "B"};
    Chart chart;
    chart.title = "Response curve, lambda " + tickLabel(curve.lambda, 0.01);
    chart.xTitle = "pixel value (0-" + std::to_string(std::max(curve.levels - 1, 0)) + ")";
    chart.yTitle = "ln exposure g(z)";
    chart.width = width;
    chart.height = height;
    chart.xMin = 0;
    chart.xMax = std::max(curve.levels - 1, 1);
    for (std::size_t c = 0; c < curve.g.size(); ++c) {
        Series series;
        if (curve.g.size() == 1)
            series = {"g(z)", {60, 60, 60}, {}};
        else if (curve.g.size() == 3)
            series = {kNames[c], kChannels[c], {}};
        else
            series = {"channel " + std::to_string(c), seriesColour(c), {}};
        for (std::size_t z = 0; z < curve.g[c].size(); ++z)
            series.points.push_back({double(z), curve.g[c][z]});
        chart.series.push_back(std::move(series));
    }
    return lineChart(chart);
}

} // namespace camhead::pictures
