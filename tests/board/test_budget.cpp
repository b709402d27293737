// The DDR budget: every figure recomputed by hand from the board, rig and design it reads, the
// frame rate that fits at exactly the usable bandwidth, and every refusal.
#include "camhead/board/board.hpp"
#include "camhead/budget/budget.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/base/file_io.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace camhead;

namespace {

const std::filesystem::path bspDir = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp";

struct Loaded {
    board::Board board;
    calib::Rig rig;
    const regs::Design* design;
};

Loaded load(const std::string& name)
{
    auto b = board::loadBoard(name, bspDir);
    REQUIRE(b);
    auto rig = calib::loadRig(b->rig, calib::RigFormat::camhead);
    REQUIRE(rig);
    const auto* design = regs::findDesign(b->design);
    REQUIRE(design);
    return {*b, *rig, design};
}

const budget::Traffic& line(const budget::Report& r, const std::string& name)
{
    for (const auto& t : r.traffic)
        if (t.name == name)
            return t;
    FAIL("no traffic line " << name);
    return r.traffic.front();
}

} // namespace

TEST_CASE("budget figures are the firmware's allocations and the masters' bytes per frame", "[budget]")
{
    const auto [board, rig, design] = load("zed-ring8");
    budget::Mode mode; // 2048x1024 K=2, 1920x1080@60
    auto r = budget::compute(board, rig, *design, mode);
    REQUIRE(r);
    CHECK(r->cameras == 8);
    // IMX219 binned mode: 182.4 MHz / (3448 pixel clocks x 1763 lines).
    CHECK(r->fps == Approx(182.4e6 / (3448.0 * 1763.0)));
    const double sensor = 8.0 * 1640 * 1232 * 6;
    CHECK(line(*r, "sensor writes").bytesPerFrame == Approx(sensor));
    CHECK(line(*r, "sensor writes").bytesPerSecond == Approx(sensor * r->fps));
    // LUT file: header 128 + 8 x 32 = 384 bytes, then W x H x K x 8.
    const double lut = 384.0 + 2048.0 * 1024 * 2 * 8;
    CHECK(line(*r, "stitcher LUT reads").bytesPerFrame == Approx(lut));
    CHECK(r->lutBytesPerOutputPixel == Approx(lut / (2048.0 * 1024)));
    CHECK(line(*r, "stitcher source reads").bytesPerFrame == Approx(sensor * 1.5));
    CHECK(line(*r, "stitcher framebuffer writes").bytesPerFrame == Approx(2048.0 * 1024 * 3));
    CHECK(line(*r, "scan-out reads").bytesPerSecond == Approx(1920.0 * 1080 * 4 * 60));
    // ZedBoard DDR3-1066 x32: 4.27 GB/s peak, 70 % usable.
    REQUIRE(r->ddr);
    CHECK(r->ddr->peakBytesPerSecond() == Approx(4.267e9).epsilon(1e-3));
    CHECK(r->usableBytesPerSecond == Approx(r->ddr->peakBytesPerSecond() * 0.7));
    CHECK_FALSE(r->fits); // RGB48 rings of eight cameras at 30 fps are more than a Zynq-7020 moves
    CHECK(r->utilisation > 3.0);

    // Memory: ring slots of stride roundup(1640 x 6, 64) = 9856 bytes x 1232 lines, page-aligned.
    REQUIRE(r->memory.size() == 4);
    CHECK(r->memory[0].name == "frame rings");
    CHECK(r->memory[0].count == 24);
    CHECK(r->memory[0].bytes == (9856u * 1232u + 4095u) / 4096u * 4096u);
    CHECK(r->memory[1].bytes == (std::uint64_t(lut) + 4095u) / 4096u * 4096u);
    CHECK(r->memory[2].bytes == 6144u * 1024u); // RGB888 stride 6144
    CHECK(r->memory[3].bytes == (7680u * 1080u + 4095u) / 4096u * 4096u);
    std::uint64_t sum = 0;
    for (const auto& m : r->memory)
        sum += m.total();
    CHECK(r->poolBytes == (sum + (1u << 20) - 1) / (1u << 20) * (1u << 20));
}

TEST_CASE("the frame rate that fits uses exactly the usable bandwidth", "[budget]")
{
    const auto [board, rig, design] = load("zed-ring8");
    for (int k : {1, 2, 4}) {
        budget::Mode mode;
        mode.k = k;
        auto r = budget::compute(board, rig, *design, mode);
        REQUIRE(r);
        mode.fps = r->maxFps;
        auto atMax = budget::compute(board, rig, *design, mode);
        REQUIRE(atMax);
        CHECK(atMax->utilisation == Approx(1.0));
        CHECK(atMax->fits == (atMax->utilisation <= 1.0));
        mode.fps = r->maxFps * 0.9;
        CHECK(budget::compute(board, rig, *design, mode)->fits);
        mode.fps = r->maxFps * 1.1;
        CHECK_FALSE(budget::compute(board, rig, *design, mode)->fits);
    }
    // The same mode on the ZCU104's DDR4-2400 x64 fits at the sensors' 30 fps.
    const auto zcu = load("zcu104-ring8");
    auto r = budget::compute(zcu.board, zcu.rig, *zcu.design, budget::Mode{});
    REQUIRE(r);
    CHECK(r->fits);
    CHECK(r->maxFps > 30);
}

TEST_CASE("an emulated board names no DDR: figures without a verdict unless one is given", "[budget]")
{
    const auto [board, rig, design] = load("emu-ring8");
    auto r = budget::compute(board, rig, *design, budget::Mode{});
    REQUIRE(r);
    CHECK(r->ddr == nullptr);
    CHECK(r->fits);
    CHECK(budget::summary(*r).find("no DDR named") != std::string::npos);
    budget::Mode mode;
    mode.ddr = "ddr3-1066-x32";
    r = budget::compute(board, rig, *design, mode);
    REQUIRE(r);
    CHECK_FALSE(r->fits);
    CHECK(budget::summary(*r).find("does not fit") != std::string::npos);
}

TEST_CASE("the budget refuses modes the design cannot run and unknown memories", "[budget]")
{
    const auto [board, rig, design] = load("zed-ring8");
    auto refused = [&](budget::Mode mode, const std::string& text) {
        auto r = budget::compute(board, rig, *design, mode);
        REQUIRE_FALSE(r);
        CHECK(r.error().code() == Errc::invalid_argument);
        INFO(r.error().message());
        CHECK(r.error().message().find(text) != std::string::npos);
    };
    budget::Mode mode;
    mode.k = 5;
    refused(mode, "K=5");
    mode = {};
    mode.width = 8192;
    refused(mode, "8192x1024");
    mode = {};
    mode.ddr = "ddr9";
    refused(mode, "unknown DDR \"ddr9\"");
    mode = {};
    mode.displayWidth = 640;
    mode.displayHeight = 0;
    refused(mode, "display");
    mode = {};
    mode.ddrEfficiency = 0;
    refused(mode, "efficiency");
    mode = {};
    mode.fps = std::nan("");
    refused(mode, "frame rate");
    // The streaming cameras are the board's slots, each its rig camera; at most the design's receivers.
    auto fewer = board;
    fewer.sensors.resize(2);
    auto two = budget::compute(fewer, rig, *design, budget::Mode{});
    REQUIRE(two);
    CHECK(two->cameras == 2);
    CHECK(two->memory[0].count == 6);
    auto big = rig;
    while (big.cameras.size() < 12)
        big.cameras.push_back(big.cameras.front());
    auto many = board;
    for (int s = 8; s < 12; ++s) {
        many.sensors.push_back(many.sensors.front());
        many.sensors.back().slot = s;
    }
    auto tooMany = budget::compute(many, big, *design, budget::Mode{});
    REQUIRE_FALSE(tooMany);
    CHECK(tooMany.error().message().find("12 sensors, design panohead 8 receivers") != std::string::npos);
    auto small = rig;
    small.cameras.resize(4);
    auto noCamera = budget::compute(board, small, *design, budget::Mode{});
    REQUIRE_FALSE(noCamera);
    CHECK(noCamera.error().message().find("sensor slot 4 has no camera in rig") != std::string::npos);
    // A part without known timing needs the frame rate.
    auto other = board;
    other.sensors.at(3).part = "cmv12000";
    auto r = budget::compute(other, rig, *design, budget::Mode{});
    REQUIRE_FALSE(r);
    CHECK(r.error().message().find("cmv12000 of slot 3 has no known frame timing") != std::string::npos);
    mode = {};
    mode.fps = 10;
    CHECK(budget::compute(other, rig, *design, mode));
}

TEST_CASE("a board file's memory.ddr must be a known preset", "[budget][board]")
{
    auto b = board::loadBoard("zed-ring8", bspDir);
    REQUIRE(b);
    CHECK(b->memory.ddr == "ddr3-1066-x32");
    std::string text = readTextFileLimited((bspDir / "zed-ring8" / "board.json").string()).value();
    const auto at = text.find("ddr3-1066-x32");
    REQUIRE(at != std::string::npos);
    text.replace(at, 13, "ddr2-800-x16");
    auto bad = board::parseBoard(text, bspDir / "zed-ring8" / "variant.json");
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("$.memory.ddr: unknown DDR \"ddr2-800-x16\" (known: ddr3-1066-x32, "
                                     "ddr4-2400-x64)") != std::string::npos);
}

TEST_CASE("what-if: rings of another pixel size scale the receiver and source traffic and the rings", "[budget]")
{
    const auto [board, rig, design] = load("zed-ring8");
    budget::Mode mode;
    mode.ringBytesPerPixel = 2; // RAW16 Bayer words instead of RGB48
    auto raw = budget::compute(board, rig, *design, mode);
    auto rgb = budget::compute(board, rig, *design, budget::Mode{});
    REQUIRE(raw);
    REQUIRE(rgb);
    CHECK(line(*raw, "sensor writes").bytesPerFrame == Approx(8.0 * 1640 * 1232 * 2));
    CHECK(line(*raw, "stitcher source reads").bytesPerFrame ==
          Approx(line(*rgb, "stitcher source reads").bytesPerFrame / 3));
    CHECK(line(*raw, "stitcher LUT reads").bytesPerFrame == line(*rgb, "stitcher LUT reads").bytesPerFrame);
    CHECK(raw->memory[0].bytes == (3328u * 1232u + 4095u) / 4096u * 4096u); // stride roundup(1640 x 2, 64)
    CHECK(raw->maxFps > rgb->maxFps);
    mode.ringBytesPerPixel = 9;
    CHECK_FALSE(budget::compute(board, rig, *design, mode));
}

TEST_CASE("what-if: a v2 mesh LUT's file bytes replace the v1 LUT's reads and memory, v1 still reported", "[budget]")
{
    const auto [board, rig, design] = load("zed-ring8");
    budget::Mode mode;
    mode.lutFileBytes = 467328; // camhead-lut build --lut-format v2, ring8 at 2048x1024
    mode.lutFormat = 2;
    auto v2 = budget::compute(board, rig, *design, mode);
    auto v1 = budget::compute(board, rig, *design, budget::Mode{});
    REQUIRE(v2);
    REQUIRE(v1);
    const double pixels = 2048.0 * 1024;
    CHECK(line(*v2, "stitcher LUT reads").bytesPerFrame == Approx(467328));
    CHECK(line(*v2, "stitcher LUT reads").detail.find("what-if") != std::string::npos);
    CHECK(v2->lutBytesPerOutputPixel == Approx(467328 / pixels));
    CHECK(v2->lutV1BytesPerOutputPixel == Approx(v1->lutBytesPerOutputPixel));
    CHECK(v1->lutV1BytesPerOutputPixel == Approx(v1->lutBytesPerOutputPixel));
    CHECK(v2->ddrBytesPerOutputPixel == Approx(v1->ddrBytesPerOutputPixel - (v1->lutBytesPerOutputPixel - 467328 / pixels)));
    CHECK(v2->maxFps > v1->maxFps);
    CHECK(v2->poolBytes < v1->poolBytes);
}
