// LUT builder: selection, K strongest, unity-sum weights, coverage, determinism, errors.
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/unity_weights.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

using namespace camhead;
using namespace camhead::lut;

namespace {

constexpr double kPi = std::numbers::pi;
const std::filesystem::path rigs = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

calib::Rig ring8()
{
    auto rig = calib::loadRig(rigs / "ring8-imx219.json", calib::RigFormat::camhead);
    REQUIRE(rig);
    return *rig;
}

PanoramaGrid grid(GridType type, int width, int height, double latLimit = kPi / 2)
{
    auto params = PanoramaGrid::defaults(type, width, height);
    if (type != GridType::rectilinear && type != GridType::cylinder) {
        params.latMin = -latLimit;
        params.latMax = latLimit;
    }
    auto result = PanoramaGrid::create(params);
    REQUIRE(result);
    return *result;
}

BuildResult build(const calib::Rig& rig, const PanoramaGrid& g, BuildOptions options)
{
    auto result = buildLut(rig, g, options);
    REQUIRE(result);
    return std::move(*result);
}

// The ring's band as its description states it: -40..+40 degrees latitude.
constexpr double kRingBand = 40 * kPi / 180;

} // namespace

TEST_CASE("the weights of every covered pixel sum exactly to one in u1.14", "[lut]")
{
    const auto rig = ring8();
    for (auto blend : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian}) {
        INFO(blendModeName(blend));
        BuildOptions options;
        options.blend = blend;
        options.k = 3;
        const auto result = build(rig, grid(GridType::equirect, 256, 128), options);
        std::size_t wrong = 0, covered = 0;
        for (int v = 0; v < 128; ++v)
            for (int u = 0; u < 256; ++u) {
                std::uint32_t sum = 0;
                for (int slot = 0; slot < 3; ++slot)
                    sum += result.lut.at(u, v, slot).weight;
                covered += sum != 0;
                wrong += sum != 0 && sum != Contribution::kWeightOne;
            }
        CHECK(covered > 0);
        CHECK(wrong == 0);
    }
}

TEST_CASE("a 360-degree ring covers 100% of its band", "[lut]")
{
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), {});
    CHECK(result.stats.uncoveredPixels == 0);
}

TEST_CASE("every direction of the ring's band is seen by at least two cameras", "[lut]")
{
    BuildOptions options;
    options.recordOverlap = true;
    const auto result = build(ring8(), grid(GridType::cpd, 256, 64, kRingBand), options);
    std::size_t single = 0;
    for (auto count : result.stats.overlap)
        single += count < 2;
    CHECK(single == 0);
}

TEST_CASE("the poles are outside the ring's coverage", "[lut]")
{
    const auto result = build(ring8(), grid(GridType::equirect, 256, 128), {});
    CHECK(result.lut.at(10, 0, 0).empty());
    CHECK(result.stats.uncoveredPixels > 0);
}

TEST_CASE("the straight-ahead pixel comes from cam0 at its principal point", "[lut]")
{
    const auto rig = ring8();
    // Even width: column 128 spans longitude 0 exactly at its left edge; use a
    // grid whose pixel centre sits on +x (odd width, odd height).
    const auto result = build(rig, grid(GridType::equirect, 255, 127), {});
    const auto c = result.lut.at(127, 63, 0);
    CHECK(c.camera == 0);
    CHECK(c.sourceX() == Approx(rig.cameras[0].cx).margin(1.0 / 32));
    CHECK(c.sourceY() == Approx(rig.cameras[0].cy).margin(1.0 / 32));
}

TEST_CASE("nearest blending keeps one camera with full weight", "[lut]")
{
    BuildOptions options;
    options.blend = BlendMode::nearest;
    options.k = 4;
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), options);
    for (int u = 0; u < 256; u += 7) {
        CHECK(result.lut.at(u, 32, 0).weight == Contribution::kWeightOne);
        CHECK(result.lut.at(u, 32, 1).empty());
    }
}

TEST_CASE("no more than K contributions are kept, the strongest first", "[lut]")
{
    BuildOptions options;
    options.k = 2;
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), options);
    for (int u = 0; u < 256; u += 5) {
        const auto first = result.lut.at(u, 32, 0);
        const auto second = result.lut.at(u, 32, 1);
        CHECK(first.weight >= second.weight);
    }
    CHECK(result.lut.entries.size() == 256u * 64u * 2u);
}

TEST_CASE("gaussian weights favour the camera whose axis is closer", "[lut]")
{
    // Column 120 of 256 is 10.5 degrees from cam0 and 34.5 from cam1.
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), {});
    const auto first = result.lut.at(120, 32, 0);
    CHECK(first.camera == 0);
    CHECK(first.weight > Contribution::kWeightOne / 2);
}

TEST_CASE("stored source positions are within the u12.4 quantization of the exact projection", "[lut]")
{
    const auto result = build(ring8(), grid(GridType::cpd, 256, 64, kRingBand), {});
    CHECK(result.stats.positionErrorMax <= std::sqrt(2.0) / 32 + 1e-12);
    CHECK(result.stats.positionErrorMean > 0);
}

TEST_CASE("the LUT does not depend on the number of threads", "[lut]")
{
    BuildOptions one, two;
    one.threads = 1;
    two.threads = 3;
    const auto g = grid(GridType::equirect, 256, 128);
    CHECK(build(ring8(), g, one).lut.entries == build(ring8(), g, two).lut.entries);
}

TEST_CASE("a LUT built into a reused table has the same bytes", "[lut]")
{
    // 1024 x 512 at K = 2 is 8 MB: a big table, which a later build of the
    // same size gets back with the previous LUT's words still in it.
    const auto g = grid(GridType::equirect, 1024, 512);
    const auto first = build(ring8(), g, {});
    const std::vector<std::uint64_t> expected(first.lut.entries.begin(), first.lut.entries.end());
    const void* firstBlock = first.lut.entries.data();
    {
        BuildOptions other;
        other.blend = BlendMode::feather;
        const auto garbage = build(ring8(), g, other); // different words in a table of the same size
        CHECK(garbage.lut.entries.size() == expected.size());
    }
    const auto again = build(ring8(), g, {});
    CHECK(again.lut.entries.data() != firstBlock); // first is still alive: not its table
    CHECK(std::equal(again.lut.entries.begin(), again.lut.entries.end(), expected.begin(), expected.end()));
}

TEST_CASE("a freed big table is handed to the next allocation of its size", "[lut]")
{
    const std::size_t bytes = std::size_t(8) << 20;
    void* block = allocateTable(bytes);
    freeTable(block, bytes);
    void* again = allocateTable(bytes);
    CHECK(again == block);
    void* other = allocateTable(bytes); // nothing cached any more: a new block
    CHECK(other != again);
    freeTable(other, bytes);
    freeTable(again, bytes);
}

TEST_CASE("vignetting gain is stored per contribution", "[lut]")
{
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), {});
    // The edge of cam0's overlap region is further from its principal point than its centre.
    const auto centre = result.lut.at(128, 32, 0);
    CHECK(centre.gainValue() == Approx(1.0).margin(1.0 / 256));
    const auto side = result.lut.at(128 - 28, 50, 1);
    CHECK(side.gainValue() > 1.05);
}

TEST_CASE("the range-term flag marks the low-confidence pixels of adaptive Gaussian blending", "[lut]")
{
    BuildOptions options;
    options.confidenceThreshold = 0.95;
    const auto result = build(ring8(), grid(GridType::equirect, 256, 64, kRingBand), options);
    CHECK_FALSE(result.lut.at(128, 32, 0).rangeTerm);  // on cam0's axis: confidence 1
    CHECK(result.lut.at(128 - 16, 32, 0).rangeTerm);   // between cam0 and cam1: cos 22.5 = 0.92
}

TEST_CASE("K above the stitcher's ceiling is refused", "[lut]")
{
    BuildOptions options;
    options.k = 5;
    auto result = buildLut(ring8(), grid(GridType::equirect, 64, 32), options);
    REQUIRE_FALSE(result);
    CHECK(result.error().message() == "K = 5 is not 1..4 (the stitcher's max_contributions)");
}

TEST_CASE("a camera wider than the u12.4 source positions is refused by name", "[lut]")
{
    auto rig = ring8();
    rig.cameras[3].width = 5000;
    rig.cameras[3].cx = 2500;
    auto result = buildLut(rig, grid(GridType::equirect, 64, 32), {});
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("camera \"cam3\": resolution 5000x1232 exceeds") == 0);
}

TEST_CASE("an invalid rig is refused before building", "[lut]")
{
    auto rig = ring8();
    rig.cameras[2].fx = -1;
    auto result = buildLut(rig, grid(GridType::equirect, 64, 32), {});
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("camera \"cam2\" (cameras[2]): fx:") == 0);
}

TEST_CASE("unity quantization hands the rounding remainder to the largest fractions", "[lut]")
{
    const std::array<double, 3> weights{1, 1, 1};
    std::array<std::uint32_t, 3> q{};
    quantizeUnitySum(weights, 16384, q);
    CHECK(q[0] + q[1] + q[2] == 16384);
    CHECK(q[0] == 5462);
    CHECK(q[2] == 5461);
}

TEST_CASE("unity quantization of all-zero weights gives zeros", "[lut]")
{
    const std::array<double, 2> weights{0, 0};
    std::array<std::uint32_t, 2> q{7, 7};
    quantizeUnitySum(weights, 16384, q);
    CHECK(q[0] + q[1] == 0);
}

TEST_CASE("a LUT beyond kMaxLutEntryBytes is refused before anything is allocated", "[lut][builder]")
{
    auto rig = calib::loadRig(rigs / "ring8-imx219.json", calib::RigFormat::camhead);
    REQUIRE(rig);
    auto huge = PanoramaGrid::create(PanoramaGrid::defaults(GridType::equirect, 65535, 65535));
    REQUIRE(huge);
    auto built = buildLut(*rig, *huge, {});
    REQUIRE_FALSE(built);
    CHECK(built.error().code() == Errc::invalid_argument);
    CHECK(built.error().message() ==
          "LUT: 65535x65535 with K=2 needs 65534 MiB of entries, more than the 1024 MiB maximum");
    // The largest documented size is still allowed by the check (8192x4096, K=4: exactly 1 GiB).
    CHECK(lutEntryBytes(8192, 4096, 4) == kMaxLutEntryBytes);
}
