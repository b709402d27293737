// camheadd --emu-truth-rig: the emulated sensors render through the truth rig while the firmware
// keeps the board's nominal one; refused on hardware and for rigs that are not the same cameras.
#include "small_ring.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/hal/file_io.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace camhead::test;

namespace {

const std::string scene = std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg";

std::string slurp(const fs::path& file)
{
    auto text = camhead::readTextFileLimited(file.string(), 64u << 20);
    REQUIRE(text);
    return *text;
}

} // namespace

TEST_CASE("camheadd: sensors render through --emu-truth-rig, the LUT stays the nominal rig's")
{
    const auto dir = scratch("truth-rig");
    const auto board = smallBoard(dir);
    auto nominal = camhead::calib::loadRig(dir / "rig.json", camhead::calib::RigFormat::camhead);
    REQUIRE(nominal);
    camhead::calib::PerturbOptions options;
    options.seed = 3;
    auto truth = camhead::calib::perturbRig(*nominal, options);
    REQUIRE(truth);
    std::ofstream(dir / "truth.json") << camhead::calib::formatCamheadRig(truth->truth);
    std::ofstream(dir / "same.json") << camhead::calib::formatCamheadRig(*nominal);
    const std::string common = "--board " + board.string() + " --frames 1 --size 256x128 --no-noise --scene " + scene;
    for (const char* name : {"nominal", "same", "truth"}) {
        fs::create_directories(dir / name);
        auto r = run(common + " --output png:" + (dir / name).string() +
                     (std::string(name) == "nominal" ? "" : " --emu-truth-rig " + (dir / (std::string(name) + ".json")).string()));
        INFO(r.out);
        REQUIRE(r.code == 0);
        // The LUT is built from the board's rig in every run: same size, same uncovered pixels.
        CHECK(r.out.find("LUT 524672 bytes") != std::string::npos);
    }
    const auto nominalPng = slurp(dir / "nominal/panorama-0001.png");
    CHECK(slurp(dir / "same/panorama-0001.png") == nominalPng); // the nominal rig as truth: nothing changes
    CHECK(slurp(dir / "truth/panorama-0001.png") != nominalPng); // the cameras really point elsewhere
}

TEST_CASE("camheadd: --emu-truth-rig is refused on hardware and for other cameras, before bring-up")
{
    const auto dir = scratch("truth-rig-bad");
    auto r = run("--board zed-ring8 --frames 1 --emu-truth-rig " + std::string(CAMHEAD_SOURCE_DIR) +
                 "/bsp/rigs/ring8-imx219.json");
    CHECK(r.code == 2);
    CHECK(r.out.find("emulated boards only") != std::string::npos);
    r = run("--board emu-ring8 --frames 1 --emu-truth-rig " + std::string(CAMHEAD_SOURCE_DIR) +
            "/bsp/rigs/hemisphere49-vga.json");
    CHECK(r.code == 2);
    CHECK(r.out.find("has 49 cameras, the nominal rig 8") != std::string::npos);
    CHECK(r.out.find("bring-up") == std::string::npos);
    const auto board = smallBoard(dir); // quarter-size sensors: the full-size rig is other cameras
    r = run("--board " + board.string() + " --frames 1 --emu-truth-rig " + std::string(CAMHEAD_SOURCE_DIR) +
            "/bsp/rigs/ring8-imx219.json");
    CHECK(r.code == 2);
    CHECK(r.out.find("is not a 410x308 fisheye camera like cam0") != std::string::npos);
    r = run("--board emu-ring8 --frames 1 --emu-truth-rig ''");
    CHECK(r.code == 2); // an empty name is not "no truth rig"
    CHECK(r.out.find("--emu-truth-rig takes a rig file") != std::string::npos);
    r = run("--board emu-ring8 --frames 1 --lat-range 0x10,20"); // decimal degrees only
    CHECK(r.code == 2);
    r = run("--board emu-ring8 --frames 1 --emu-truth-rig /nonexistent.json");
    CHECK(r.code == 2);
    CHECK(r.out.find("/nonexistent.json") != std::string::npos);
}
