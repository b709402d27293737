// camheadd --flow on over a turning emulated scene (--scene-yaw-rate): the panorama's flow is the known yaw motion.
#include "camheadd_run.hpp"
#include "small_ring.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

using Json = nlohmann::json;
namespace fs = std::filesystem;
using namespace camhead::test;

namespace {

const fs::path sourceDir = CAMHEAD_SOURCE_DIR;
const fs::path scene = fs::path(CAMHEAD_DATA_DIR) / "hdr" / "studio.exr";

// The IMX219 driver's default mode runs at 30.0 fps: 1763 lines of 3448
// pixel clocks at 182.4 MHz, and the frame-sync trigger adds 1000 ticks of
// the 100 MHz AXI clock (drivers/imx219.hpp, pipeline/streamer.cpp).
constexpr double framePeriodS = 1763.0 * 3448.0 / 182.4e6 + 1000.0 / 100e6;
constexpr int panoramaWidth = 128, frames = 20;
// One panorama column per frame: 360 deg / 128 columns in 33.34 ms.
constexpr double yawRateDegPerS = 360.0 / panoramaWidth / framePeriodS;

std::string common(const fs::path& dir, const fs::path& board)
{
    return " --board " + board.string() + " --bsp-dir " + (sourceDir / "bsp").string() + " --scene " + scene.string() +
           " --size " + std::to_string(panoramaWidth) + "x64 --flow on --lut-cache " +
           (dir / "lut-cache").string();
}

} // namespace

TEST_CASE("camheadd --scene-yaw-rate: the panorama's flow near the equator is the yaw motion, static gives zero")
{
    const auto dir = scratch("flow-yaw");
    const auto board = smallRing(dir);
    // The rate through the config file (a JSON number), the rest as flags.
    std::ofstream(dir / "config.json") << Json{{"scene-yaw-rate", yawRateDegPerS}}.dump();
    auto r = run(common(dir, board) + " --no-noise --config " + (dir / "config.json").string() + " --frames " +
                 std::to_string(frames) + " --stats-json " + (dir / "moving.json").string());
    INFO(r.out);
    REQUIRE(r.code == 0);
    const Json moving = readJson(dir / "moving.json");
    // 20 frames are 19 frame periods apart, after the bring-up.
    CHECK(moving["virtual_s"].get<double>() > (frames - 1) * framePeriodS);
    REQUIRE(moving.contains("flow"));
    const Json& band = moving["flow"]["equator"];
    CHECK(band["window"] == Json::array({8, 21, 120, 43}));
    // Counter-clockwise seen from above: every scene point's longitude grows,
    // and the panorama's columns run towards decreasing longitude, so the
    // image moves left by one column per frame.
    const double expected = -yawRateDegPerS * framePeriodS * panoramaWidth / 360.0;
    const double u = band["mean_u"].get<double>(), v = band["mean_v"].get<double>();
    const double magnitude = band["mean_magnitude"].get<double>();
    std::printf("turning studio.exr at %.3f deg/s, 128x64, %d frames: equator mean u %.4f (expected %.4f), v %.4f, "
                "|w| %.4f px/frame\n",
                yawRateDegPerS, frames, u, expected, v, magnitude);
    // Bound: 0.1 px (10 %). The filter converges to within ~0.05-0.1 px on
    // synthetic translations of this size (tests/flow); here the panorama
    // also carries the stitcher's bilinear resampling and feathered seams
    // between eight cameras, and the band excludes the poles' black bands
    // and the wrap-around edges the filter sees as borders.
    CHECK(u == Approx(expected).margin(0.1));
    CHECK(std::abs(v) < 0.05);
    CHECK(magnitude == Approx(std::abs(expected)).margin(0.1));

    // Turning the other way (a flag this time, fewer frames): the image moves right.
    r = run(common(dir, board) + " --no-noise --scene-yaw-rate " + std::to_string(-yawRateDegPerS) +
            " --frames 12 --stats-json " + (dir / "reverse.json").string());
    INFO(r.out);
    REQUIRE(r.code == 0);
    const double reverseU = readJson(dir / "reverse.json")["flow"]["equator"]["mean_u"].get<double>();
    std::printf("turning the other way, 12 frames: equator mean u %.4f (expected %.4f)\n", reverseU, -expected);
    CHECK(reverseU == Approx(-expected).margin(0.1));

    // The same scene standing still, with sensor noise: no flow.
    r = run(common(dir, board) + " --scene-yaw-rate 0 --frames 8 --stats-json " + (dir / "static.json").string());
    INFO(r.out);
    REQUIRE(r.code == 0);
    const Json still = readJson(dir / "static.json")["flow"]["equator"];
    std::printf("static studio.exr with noise, 8 frames: equator mean u %.5f, v %.5f, |w| %.5f px/frame\n",
                still["mean_u"].get<double>(), still["mean_v"].get<double>(), still["mean_magnitude"].get<double>());
    CHECK(still["mean_magnitude"].get<double>() < 0.02);
    CHECK(std::abs(still["mean_u"].get<double>()) < 0.02);
}

TEST_CASE("camheadd --scene-yaw-rate: bad values are usage errors, hardware boards refuse it, --help lists it")
{
    for (const char* value : {"fast", "1e9", "nan", "12deg"}) {
        const auto r = run(std::string(" --board emu-ring8 --scene-yaw-rate ") + value);
        INFO(value << ": " << r.out);
        CHECK(r.code == 2);
        CHECK(r.out.find("--scene-yaw-rate takes degrees per second within -3600..3600, got '" + std::string(value) +
                         "'") != std::string::npos);
    }
    const auto hw = run(" --board zcu104-ring8 --bsp-dir " + (sourceDir / "bsp").string() + " --scene-yaw-rate 10");
    INFO(hw.out);
    CHECK(hw.code == 2);
    CHECK(hw.out.find("--scene-yaw-rate works on emulated boards only; zcu104-ring8 is hardware") != std::string::npos);
    const auto help = run(" --help");
    CHECK(help.out.find("--scene-yaw-rate DEG_PER_S") != std::string::npos);
}
