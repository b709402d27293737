// Video timing controller and scan-out models: lock, frame starts in virtual time, captures,
// underruns.
#include "camhead/hal/emu/adv7511_model.hpp"
#include "camhead/hal/emu/scanout_model.hpp"
#include "camhead/hal/emu/vtc_model.hpp"
#include "camhead/regs/panohead/scanout.hpp"
#include "camhead/regs/panohead/vtc.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::emu;
using namespace std::chrono_literals;
namespace vtc = camhead::regs::panohead::vtc;
namespace so = camhead::regs::panohead::scanout;

namespace {

const regs::IpCore& core(const char* name)
{
    return *regs::findDesign("panohead")->findIpCore(name);
}

// A 64x32 mode at 60 Hz: large blanking keeps the pixel clock in the lock range.
void programSmallMode(VtcModel& model)
{
    // 64x32 active, 1250 x 400 total at 30 MHz = 60 Hz.
    REQUIRE(model.mmioWrite(vtc::H_ACTIVE::offset, 64));
    REQUIRE(model.mmioWrite(vtc::H_FP::offset, 400));
    REQUIRE(model.mmioWrite(vtc::H_SYNC::offset, 386));
    REQUIRE(model.mmioWrite(vtc::H_BP::offset, 400));
    REQUIRE(model.mmioWrite(vtc::V_ACTIVE::offset, 32));
    REQUIRE(model.mmioWrite(vtc::V_FP::offset, 100));
    REQUIRE(model.mmioWrite(vtc::V_SYNC::offset, 68));
    REQUIRE(model.mmioWrite(vtc::V_BP::offset, 200));
    REQUIRE(model.mmioWrite(vtc::PIXEL_CLOCK_KHZ::offset, 30'000));
}

} // namespace

TEST_CASE("the timing controller resets to 1080p60 from the register map and is locked",
          "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    CHECK(*model.mmioRead(vtc::H_ACTIVE::offset) == vtc::H_ACTIVE::reset);
    CHECK(*model.mmioRead(vtc::H_TOTAL::offset) == 2200);
    CHECK(*model.mmioRead(vtc::V_TOTAL::offset) == 1125);
    CHECK(*model.mmioRead(vtc::POLARITY::offset) == 7);
    CHECK(vtc::STATUS::LOCKED::get(*model.mmioRead(vtc::STATUS::offset)) == 1);
    CHECK(model.framePeriod().count() == 2200LL * 1125 * 1'000'000 / 148'500);
}

TEST_CASE("totals follow the programmed porches and sync widths", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    programSmallMode(model);
    CHECK(*model.mmioRead(vtc::H_TOTAL::offset) == 1250);
    CHECK(*model.mmioRead(vtc::V_TOTAL::offset) == 400);
    CHECK(model.locked());
}

TEST_CASE("an inconsistent timing drops the lock and says why", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    REQUIRE(model.mmioWrite(vtc::V_SYNC::offset, 0));
    CHECK_FALSE(model.locked());
    CHECK(model.lockProblem() == "vertical sync is 0");
    REQUIRE(model.mmioWrite(vtc::V_SYNC::offset, 5));
    REQUIRE(model.mmioWrite(vtc::PIXEL_CLOCK_KHZ::offset, 1'000));
    CHECK(model.lockProblem() == "pixel clock 1000 kHz is outside 10..600 MHz");
    REQUIRE(model.mmioWrite(vtc::PIXEL_CLOCK_KHZ::offset, 600'000));
    CHECK(model.lockProblem() == "refresh 242.424242 Hz is outside 1..240 Hz");
    REQUIRE(model.mmioWrite(vtc::PIXEL_CLOCK_KHZ::offset, 148'500));
    CHECK(model.locked());
}

TEST_CASE("the timing registers it computes are read-only", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    auto status = model.mmioWrite(vtc::H_TOTAL::offset, 1);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::refused);
}

TEST_CASE("an enabled, locked generator starts a frame every frame period", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    programSmallMode(model);
    std::vector<std::pair<int, int>> starts;
    model.onFrameStart([&](int w, int h) { starts.emplace_back(w, h); });
    clock.advance(100ms);
    CHECK(starts.empty()); // disabled
    REQUIRE(model.mmioWrite(vtc::CTRL::offset, vtc::CTRL::ENABLE::make(1)));
    const Nanos period = model.framePeriod();
    CHECK(period.count() == 1250LL * 400 * 1'000'000 / 30'000);
    clock.advance(period * 3);
    CHECK(starts.size() == 3);
    CHECK(starts.front() == std::pair<int, int>{64, 32});
    CHECK(*model.mmioRead(vtc::FRAME_COUNT::offset) == 3);
    REQUIRE(model.mmioWrite(vtc::CTRL::offset, 0));
    clock.advance(period * 3);
    CHECK(starts.size() == 3);
}

TEST_CASE("losing the lock stops the frame starts", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    programSmallMode(model);
    int starts = 0;
    model.onFrameStart([&](int, int) { ++starts; });
    REQUIRE(model.mmioWrite(vtc::CTRL::offset, vtc::CTRL::ENABLE::make(1)));
    clock.advance(model.framePeriod());
    REQUIRE(starts == 1);
    REQUIRE(model.mmioWrite(vtc::H_SYNC::offset, 0));
    clock.advance(100ms);
    CHECK(starts == 1);
}

TEST_CASE("IN_VBLANK is set after the active lines of a frame", "[emu][vtc]")
{
    VirtualClock clock;
    VtcModel model("vtc", core("vtc"), clock);
    programSmallMode(model);
    REQUIRE(model.mmioWrite(vtc::CTRL::offset, vtc::CTRL::ENABLE::make(1)));
    const Nanos period = model.framePeriod();
    clock.advance(period);
    // Line time = 1250 / 30 MHz; line 10 is active, line 32 blank.
    const Nanos line(1250LL * 1'000'000 / 30'000);
    clock.advance(line * 10);
    CHECK(vtc::STATUS::IN_VBLANK::get(*model.mmioRead(vtc::STATUS::offset)) == 0);
    clock.advance(line * 25);
    CHECK(vtc::STATUS::IN_VBLANK::get(*model.mmioRead(vtc::STATUS::offset)) == 1);
}

namespace {

struct Output {
    EmuMemory memory{0x1000'0000, 1 << 20};
    ScanoutModel scanout{"scanout", core("scanout"), memory};

    // Two 64x32 XRGB framebuffers, 256-byte stride, filled with their index + 1.
    void program()
    {
        for (std::uint32_t i = 0; i < 2; ++i) {
            const std::uint64_t base = 0x1000'0000 + i * 0x4000;
            auto fb = memory.map(base, 256 * 32);
            REQUIRE(fb);
            std::fill(fb->begin(), fb->end(), std::uint8_t(i + 1));
            REQUIRE(scanout.mmioWrite(so::FB_ADDR::offset(i), std::uint32_t(base)));
        }
        REQUIRE(scanout.mmioWrite(so::STRIDE::offset, 256));
        REQUIRE(scanout.mmioWrite(so::CTRL::offset, so::CTRL::ENABLE::make(1)));
    }
};

} // namespace

TEST_CASE("the scan-out resets to XRGB8888 with nothing scanned", "[emu][scanout]")
{
    Output out;
    CHECK(so::FORMAT::PIXEL::get(*out.scanout.mmioRead(so::FORMAT::offset)) ==
          so::FORMAT::PIXEL::XRGB8888);
    CHECK(*out.scanout.mmioRead(so::FRAME_COUNT::offset) == 0);
    out.scanout.frameStart(64, 32); // disabled: nothing happens
    CHECK(out.scanout.captures().empty());
}

TEST_CASE("each frame start captures the shown framebuffer's active area as raw bytes",
          "[emu][scanout]")
{
    Output out;
    out.program();
    auto fb = out.memory.map(0x1000'0000 + 5 * 256 + 7 * 4, 4);
    REQUIRE(fb);
    (*fb)[0] = 0x11; // B of pixel (7, 5)
    (*fb)[2] = 0x33; // R
    out.scanout.frameStart(64, 32);
    REQUIRE(out.scanout.captures().size() == 1);
    const auto& frame = out.scanout.captures().back();
    CHECK(frame.width == 64);
    CHECK(frame.height == 32);
    CHECK(frame.bytesPerPixel == 4);
    CHECK(frame.framebuffer == 0);
    REQUIRE(frame.bytes.size() == 64u * 32u * 4u);
    CHECK(frame.bytes[(5 * 64 + 7) * 4] == 0x11);
    CHECK(frame.bytes[(5 * 64 + 7) * 4 + 2] == 0x33);
    CHECK(frame.bytes[0] == 1);
    CHECK(*out.scanout.mmioRead(so::FRAME_COUNT::offset) == 1);
    CHECK(so::STATUS::ACTIVE::get(*out.scanout.mmioRead(so::STATUS::offset)) == 1);
}

TEST_CASE("with FLIP_ON_VSYNC a new framebuffer index waits for the next frame start",
          "[emu][scanout]")
{
    Output out;
    out.program();
    REQUIRE(out.scanout.mmioWrite(so::CTRL::offset,
                                  so::CTRL::ENABLE::make(1) | so::CTRL::FLIP_ON_VSYNC::make(1)));
    REQUIRE(out.scanout.mmioWrite(so::FB_INDEX::offset, 1));
    const auto status = *out.scanout.mmioRead(so::STATUS::offset);
    CHECK(so::STATUS::FLIP_PENDING::get(status) == 1);
    CHECK(so::STATUS::SHOWN::get(status) == 0);
    out.scanout.frameStart(64, 32);
    CHECK(out.scanout.captures().back().framebuffer == 1);
    CHECK(out.scanout.captures().back().bytes[0] == 2);
    CHECK(so::STATUS::FLIP_PENDING::get(*out.scanout.mmioRead(so::STATUS::offset)) == 0);
}

TEST_CASE("without FLIP_ON_VSYNC a new framebuffer index applies at once", "[emu][scanout]")
{
    Output out;
    out.program();
    REQUIRE(out.scanout.mmioWrite(so::FB_INDEX::offset, 1));
    CHECK(so::STATUS::SHOWN::get(*out.scanout.mmioRead(so::STATUS::offset)) == 1);
}

TEST_CASE("an unreadable framebuffer underruns every line and captures nothing", "[emu][scanout]")
{
    Output out;
    out.program();
    REQUIRE(out.scanout.mmioWrite(so::FB_ADDR::offset(0), 0x2000'0000)); // outside DDR
    out.scanout.frameStart(64, 32);
    CHECK(out.scanout.captures().empty());
    CHECK(out.scanout.lastError() == "scanout: framebuffer 0 at 0x20000000 stride 256 format 1 "
                                     "cannot supply 64x32 pixels");
    CHECK(*out.scanout.mmioRead(so::UNDERRUN_COUNT::offset) == 32);
    CHECK(*out.scanout.mmioRead(so::UNDERRUN_COUNT::offset) == 0); // read clears
}

TEST_CASE("a stride too small for the timing's active width underruns", "[emu][scanout]")
{
    Output out;
    out.program();
    out.scanout.frameStart(128, 32); // 128 XRGB pixels need 512 bytes per line
    CHECK(out.scanout.captures().empty());
    CHECK(*out.scanout.mmioRead(so::UNDERRUN_COUNT::offset) == 32);
}

TEST_CASE("the capture sink keeps only the newest frames", "[emu][scanout]")
{
    Output out;
    out.program();
    out.scanout.setCaptureLimit(2);
    for (int i = 0; i < 5; ++i)
        out.scanout.frameStart(64, 32);
    REQUIRE(out.scanout.captures().size() == 2);
    CHECK(out.scanout.captures().front().frameNumber == 4);
    CHECK(out.scanout.takeCaptures().back().frameNumber == 5);
    CHECK(out.scanout.captures().empty());
}

TEST_CASE("the timing controller drives the scan-out in virtual time", "[emu][vtc][scanout]")
{
    VirtualClock clock;
    VtcModel timing("vtc", core("vtc"), clock);
    Output out;
    out.program();
    programSmallMode(timing);
    timing.onFrameStart([&](int w, int h) { out.scanout.frameStart(w, h); });
    REQUIRE(timing.mmioWrite(vtc::CTRL::offset, vtc::CTRL::ENABLE::make(1)));
    clock.advance(timing.framePeriod() * 2);
    CHECK(out.scanout.captures().size() == 2);
    CHECK(out.scanout.captures().back().width == 64);
}

TEST_CASE("a virtual monitor EDID that never ends is refused at 32 KiB", "[emu][hdmi]")
{
    auto monitor = VirtualMonitor::fromFile("/dev/zero");
    REQUIRE_FALSE(monitor);
    CHECK(monitor.error().code() == Errc::refused);
    CHECK(monitor.error().message() ==
          "the virtual monitor's EDID: /dev/zero: larger than the limit of 32768 bytes");
    auto absent = VirtualMonitor::fromFile("/nonexistent/monitor.bin");
    REQUIRE_FALSE(absent);
    CHECK(absent.error().code() == Errc::not_found);
}
