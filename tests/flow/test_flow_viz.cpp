// Flow pictures: Middlebury colour wheel directions, magnitude map, per-region mean magnitude.
#include "camhead/flow/flow_viz.hpp"

#include <catch2/catch.hpp>

using namespace camhead::flow;

namespace {

FlowField constant(int w, int h, float u, float v)
{
    return {Plane<float>(w, h, u), Plane<float>(w, h, v)};
}

std::array<int, 3> rgb(const camhead::image::Image8& img, int x, int y)
{
    const std::size_t at = (std::size_t(y) * img.width + x) * 3;
    return {img.samples[at], img.samples[at + 1], img.samples[at + 2]};
}

} // namespace

TEST_CASE("Zero flow is white on the colour wheel", "[flow]")
{
    const auto img = colourWheel(constant(4, 3, 0, 0), 1.0f);
    REQUIRE(img.width == 4);
    REQUIRE(img.height == 3);
    REQUIRE(img.channels == 3);
    CHECK(rgb(img, 2, 1) == std::array<int, 3>{255, 255, 255});
}

TEST_CASE("Full-length flow takes the Middlebury hues by direction", "[flow]")
{
    // right red, down yellow, left cyan, up blue-violet
    const auto right = rgb(colourWheel(constant(2, 2, 1, 0), 1.0f), 0, 0);
    CHECK(right[0] == 255);
    CHECK(right[1] < 10);
    CHECK(right[2] < 60);
    const auto down = rgb(colourWheel(constant(2, 2, 0, 1), 1.0f), 0, 0);
    CHECK(down[0] == 255);
    CHECK(down[1] > 180);
    CHECK(down[2] < 10);
    const auto left = rgb(colourWheel(constant(2, 2, -1, 0), 1.0f), 0, 0);
    CHECK(left[0] < 10);
    CHECK(left[1] > 150);
    CHECK(left[2] == 255);
    const auto up = rgb(colourWheel(constant(2, 2, 0, -1), 1.0f), 0, 0);
    CHECK(up[1] < 10);
    CHECK(up[2] == 255);
}

TEST_CASE("Half-length flow is half saturated and flow beyond the maximum darker", "[flow]")
{
    const auto half = rgb(colourWheel(constant(2, 2, 0.5f, 0), 1.0f), 0, 0);
    CHECK(half[0] == 255);
    CHECK(std::abs(half[1] - 127) <= 2);
    const auto beyond = rgb(colourWheel(constant(2, 2, 2.0f, 0), 1.0f), 0, 0);
    CHECK(std::abs(beyond[0] - 191) <= 1);
}

TEST_CASE("The magnitude image scales to the largest flow", "[flow]")
{
    FlowField f = constant(4, 1, 0, 0);
    f.u.at(1, 0) = 3.0f;
    f.v.at(1, 0) = 4.0f; // |w| = 5
    f.u.at(2, 0) = 2.5f;
    const auto img = magnitudeImage(f);
    REQUIRE(img.channels == 1);
    CHECK(img.samples == std::vector<std::uint8_t>{0, 255, 128, 0});
    CHECK(magnitudeImage(f, 10.0f).samples[1] == 128);
}

TEST_CASE("Mean magnitude is reported per grid region", "[flow]")
{
    FlowField f = constant(4, 2, 0, 0);
    for (int y = 0; y < 2; ++y) {
        f.u.at(2, y) = 1.0f;
        f.u.at(3, y) = -3.0f;
    }
    const auto m = meanMagnitudePerRegion(f, 2, 1);
    REQUIRE(m.size() == 2);
    CHECK(m[0] == 0.0f);
    CHECK(m[1] == Approx(2.0f));
    CHECK(meanMagnitudePerRegion(f, 100, 100).size() == 8);
}
