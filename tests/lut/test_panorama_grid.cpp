// Panorama grids: the project's equirectangular convention, equal-area rows, inverses, refinement.
#include "camhead/lut/panorama_grid.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using namespace camhead::lut;

namespace {

constexpr double kPi = std::numbers::pi;

PanoramaGrid makeGrid(GridType type, int width = 256, int height = 128)
{
    auto grid = PanoramaGrid::create(PanoramaGrid::defaults(type, width, height));
    REQUIRE(grid);
    return *grid;
}

// Share of the sphere falling into each row, counted over a Fibonacci sphere
// (an almost uniform point set) through the grid's own inverse.
std::vector<double> rowShares(const PanoramaGrid& grid, int points)
{
    std::vector<double> counts(std::size_t(grid.height()), 0);
    const double golden = kPi * (3 - std::sqrt(5.0));
    for (int i = 0; i < points; ++i) {
        const double z = 1 - (i + 0.5) * 2 / points;
        const double r = std::sqrt(1 - z * z);
        const Eigen::Vector3d omega(r * std::cos(golden * i), r * std::sin(golden * i), z);
        const auto pixel = grid.pixelOf(omega);
        REQUIRE(pixel);
        counts[std::size_t(pixel->y())] += 1.0 / points;
    }
    return counts;
}

double worstDeviation(const std::vector<double>& shares)
{
    const double mean = 1.0 / double(shares.size());
    double worst = 0;
    for (double share : shares)
        worst = std::max(worst, std::abs(share - mean) / mean);
    return worst;
}

} // namespace

TEST_CASE("the centre column of an equirect panorama looks along +x", "[lut][grid]")
{
    const auto grid = makeGrid(GridType::equirect);
    CHECK((grid.directionAt(128, 64) - Eigen::Vector3d::UnitX()).norm() < 1e-12);
}

TEST_CASE("the left quarter of an equirect panorama looks along +y", "[lut][grid]")
{
    const auto grid = makeGrid(GridType::equirect);
    CHECK((grid.directionAt(64, 64) - Eigen::Vector3d::UnitY()).norm() < 1e-12);
}

TEST_CASE("the top row of an equirect panorama looks up", "[lut][grid]")
{
    const auto grid = makeGrid(GridType::equirect);
    CHECK(grid.direction(17, 0).z() > std::cos(kPi / 128));
    CHECK(grid.direction(17, 127).z() < -std::cos(kPi / 128));
}

TEST_CASE("equirect pixel u, v has longitude pi (1 - 2 (u + 0.5) / W)", "[lut][grid]")
{
    const auto grid = makeGrid(GridType::equirect);
    const auto omega = grid.direction(200, 30);
    const double phi = kPi * (1 - 2 * (200 + 0.5) / 256);
    const double theta = kPi / 2 - kPi * (30 + 0.5) / 128;
    CHECK((omega - Eigen::Vector3d(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi),
                                   std::sin(theta)))
              .norm() < 1e-12);
}

TEST_CASE("constant-pixel-density rows cover equal solid angles within 1%", "[lut][grid]")
{
    CHECK(worstDeviation(rowShares(makeGrid(GridType::cpd), 400000)) < 0.01);
}

TEST_CASE("equiangular rows do not cover equal solid angles", "[lut][grid]")
{
    CHECK(worstDeviation(rowShares(makeGrid(GridType::equirect), 400000)) > 0.5);
}

TEST_CASE("pixelOf inverts the direction of every grid type", "[lut][grid]")
{
    for (auto type : {GridType::equirect, GridType::cpd, GridType::cylinder, GridType::rectilinear}) {
        INFO(gridTypeName(type));
        const auto grid = makeGrid(type);
        for (int v = 1; v < 128; v += 9)
            for (int u = 3; u < 256; u += 13) {
                const auto pixel = grid.pixelOf(grid.direction(u, v));
                REQUIRE(pixel);
                CHECK((*pixel - Eigen::Vector2d(u + 0.5, v + 0.5)).norm() < 1e-9);
            }
    }
}

TEST_CASE("the default cylinder band has square pixels at the horizon", "[lut][grid]")
{
    const auto grid = makeGrid(GridType::cylinder, 256, 64);
    const double columnStep = 2 * kPi / 256;
    const double rowStep = std::tan(grid.latitudeAt(32.5)) - std::tan(grid.latitudeAt(31.5));
    CHECK(std::abs(rowStep) == Approx(columnStep));
}

TEST_CASE("a rectilinear view centred on yaw 90 looks along +y", "[lut][grid]")
{
    auto params = PanoramaGrid::defaults(GridType::rectilinear, 320, 240);
    params.yaw = kPi / 2;
    auto grid = PanoramaGrid::create(params);
    REQUIRE(grid);
    CHECK((grid->directionAt(160, 120) - Eigen::Vector3d::UnitY()).norm() < 1e-12);
}

TEST_CASE("a refined region samples the same directions more densely", "[lut][grid]")
{
    const auto coarse = makeGrid(GridType::cpd);
    auto fine = coarse.refined(64, 32, 96, 48, 256, 128);
    REQUIRE(fine);
    // The fine grid's corner is the coarse region's corner; 8x finer horizontally.
    CHECK((fine->directionAt(0, 0) - coarse.directionAt(64, 32)).norm() < 1e-12);
    CHECK((fine->directionAt(256, 128) - coarse.directionAt(96, 48)).norm() < 1e-12);
    CHECK((fine->directionAt(8, 0) - coarse.directionAt(65, 32)).norm() < 1e-12);
}

TEST_CASE("grids refuse parameters they cannot represent", "[lut][grid]")
{
    auto params = PanoramaGrid::defaults(GridType::cylinder, 256, 128);
    params.latMax = kPi / 2;
    auto grid = PanoramaGrid::create(params);
    REQUIRE_FALSE(grid);
    CHECK(grid.error().message().find("grid: a cylinder cannot reach the poles") == 0);
    CHECK_FALSE(PanoramaGrid::create(PanoramaGrid::defaults(GridType::equirect, 0, 128)));
    params = PanoramaGrid::defaults(GridType::rectilinear, 256, 128);
    params.hfov = kPi;
    CHECK_FALSE(PanoramaGrid::create(params));
}
