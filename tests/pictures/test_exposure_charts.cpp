// The exposure/gain chart and the response-curve chart.
#include "camhead/pictures/chart.hpp"
#include "camhead/pictures/exposure_charts.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::countColour;
using camhead::pictures::test::whole;

TEST_CASE("the exposure chart stacks exposure and gain with a line per camera", "[pictures][exposure]")
{
    std::vector<CameraExposure> cameras;
    for (int c = 0; c < 3; ++c) {
        CameraExposure cam{"cam " + std::to_string(c), {}};
        for (int f = 0; f < 90; ++f)
            cam.samples.push_back({f, 2000.0 + 300.0 * c + 40.0 * f, 1.0 + 0.02 * f * (c + 1)});
        cameras.push_back(cam);
    }
    const auto im = exposureChart(cameras, 900);
    CHECK(im.width == 900);
    CHECK(im.height > 2 * 900 * 9 / 20); // two charts and a legend
    for (int c = 0; c < 3; ++c) {
        INFO("camera " << c);
        // In the exposure chart (top), the gain chart (below it) and the legend.
        CHECK(countColour(im, seriesColour(std::size_t(c)), {0, 0, 900, 405}) > 300);
        CHECK(countColour(im, seriesColour(std::size_t(c)), {0, 405, 900, 405}) > 300);
    }
    CHECK(countColour(im, seriesColour(3), whole(im)) == 0);
    camhead::pictures::test::keep(im, "exposure.png");

    // Exposures over three decades go on a log axis; an empty input still draws.
    cameras[0].samples[10].exposureUs = 20;
    camhead::pictures::test::keep(exposureChart(cameras, 900), "exposure-log.png");
    CHECK(exposureChart({}, 400).width == 400);
}

TEST_CASE("the response chart has one line per channel in R, G, B over 0..255", "[pictures][response]")
{
    exposure::ResponseCurve curve;
    curve.levels = 256;
    curve.lambda = 50;
    for (int c = 0; c < 3; ++c) {
        std::vector<double> g;
        for (int z = 0; z < 256; ++z)
            g.push_back(std::log((z + 1.0) / 128.0) * (1.0 + 0.1 * c));
        curve.g.push_back(g);
    }
    const auto im = responseChart(curve);
    CHECK(im.width == 900);
    for (Rgb colour : {Rgb{210, 35, 40}, Rgb{40, 150, 40}, Rgb{31, 100, 180}})
        CHECK(countColour(im, colour, whole(im)) > 500);
    camhead::pictures::test::keep(im, "response.png");

    curve.g.resize(1);
    const auto grey = responseChart(curve);
    CHECK(countColour(grey, Rgb{210, 35, 40}, whole(grey)) == 0);
    CHECK(countColour(grey, Rgb{60, 60, 60}, whole(grey)) > 500);
}
