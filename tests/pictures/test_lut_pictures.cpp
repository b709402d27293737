// Coverage and seam maps: the plain maps' pixels, and the legends of the annotated ones.
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/pictures/lut_pictures.hpp"
#include "samples.hpp"

#include <catch2/catch.hpp>

#include <set>

using namespace camhead;
using namespace camhead::pictures;
using camhead::pictures::test::countColour;

namespace {

lut::BuildResult ring8Lut(int width, int height)
{
    auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                              calib::RigFormat::camhead);
    REQUIRE(rig);
    auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, width, height));
    REQUIRE(grid);
    lut::BuildOptions options;
    options.blend = lut::BlendMode::feather;
    options.k = 2;
    options.recordOverlap = true;
    auto built = lut::buildLut(*rig, *grid, options);
    REQUIRE(built);
    return std::move(*built);
}

// Where `inner` sits in `outer`: the first row at which it matches, or -1.
int rowOf(const image::Image8& outer, const image::Image8& inner)
{
    for (int y = 0; y + inner.height <= outer.height; ++y)
        if (camhead::pictures::test::containsAt(outer, inner, 0, y))
            return y;
    return -1;
}

} // namespace

TEST_CASE("the coverage map mixes the camera colours and is black where no camera sees", "[pictures][lut]")
{
    const auto built = ring8Lut(256, 128);
    const auto& table = built.lut;
    const auto map = coverageImage(table);
    REQUIRE(map.width == 256);
    REQUIRE(map.height == 128);
    CHECK(map.channels == 3);
    // A pixel with a single full-weight contribution is that camera's colour.
    int single = 0;
    for (int v = 0; v < table.grid.height; ++v)
        for (int u = 0; u < table.grid.width; ++u) {
            const auto first = table.at(u, v, 0);
            if (first.empty()) {
                CHECK(pixel(map, u, v) == kBlack);
            } else if (first.weightValue() == 1.0) {
                ++single;
                CHECK(pixel(map, u, v) == cameraColour(first.camera));
            }
        }
    CHECK(single > 0);
    // Neighbouring cameras get distinct colours.
    std::set<std::tuple<int, int, int>> colours;
    for (int i = 0; i < 8; ++i) {
        const Rgb c = cameraColour(i);
        colours.insert({c.r, c.g, c.b});
    }
    CHECK(colours.size() == 8);
}

TEST_CASE("the annotated coverage map has every camera's swatch in its legend strip", "[pictures][lut]")
{
    const auto built = ring8Lut(512, 256);
    const auto plain = coverageImage(built.lut);
    const auto annotated = annotatedCoverage(built.lut);
    const int top = rowOf(annotated, plain);
    REQUIRE(top > 0); // a title above, the map unchanged below it
    const Rect legend{0, top + plain.height, annotated.width, annotated.height - top - plain.height};
    REQUIRE(legend.h > 0);
    REQUIRE(built.lut.cameras.size() == 8);
    for (int i = 0; i < 8; ++i) {
        INFO("cam " << i);
        CHECK(countColour(annotated, cameraColour(i), legend) >= 25);
    }
    CHECK(countColour(annotated, kInk, legend) > 100); // the labels
    camhead::pictures::test::keep(annotated, "coverage.png");
}

TEST_CASE("the seam map colours overlap counts, draws seams, and its legend has every class", "[pictures][lut]")
{
    const auto built = ring8Lut(512, 256);
    const auto& table = built.lut;
    const auto plain = seamsImage(table, built.stats.overlap);
    for (int v = 0; v < table.grid.height; v += 7)
        for (int u = 0; u + 1 < table.grid.width; u += 5) {
            const std::size_t at = std::size_t(v) * std::size_t(table.grid.width) + std::size_t(u);
            const bool seam = table.at(u + 1, v, 0).camera != table.at(u, v, 0).camera ||
                              (v + 1 < table.grid.height && table.at(u, v + 1, 0).camera != table.at(u, v, 0).camera);
            CHECK(pixel(plain, u, v) == (seam ? kSeamColour : overlapColour(built.stats.overlap[at])));
        }
    CHECK(countColour(plain, kSeamColour, camhead::pictures::test::whole(plain)) > 0);
    // No overlap record: every pixel counts 0 (black) apart from the seams.
    const auto noOverlap = seamsImage(table, {});
    CHECK(countColour(noOverlap, overlapColour(1), camhead::pictures::test::whole(noOverlap)) == 0);

    const auto annotated = annotatedSeams(table, built.stats.overlap);
    const int top = rowOf(annotated, plain);
    REQUIRE(top > 0);
    const Rect legend{0, top + plain.height, annotated.width, annotated.height - top - plain.height};
    for (int count = 0; count <= 5; ++count) {
        INFO(count << " cameras");
        CHECK(countColour(annotated, overlapColour(count), legend) >= 25);
    }
    CHECK(overlapColour(9) == overlapColour(5));
    CHECK(countColour(annotated, kSeamColour, legend) >= 25);
    camhead::pictures::test::keep(annotated, "seams.png");
}
