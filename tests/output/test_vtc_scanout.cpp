// VTC and scan-out drivers against their models: programming, lock, refusals, underruns.
#include "camhead/drivers/scanout.hpp"
#include "camhead/drivers/vtc.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/scanout_model.hpp"
#include "camhead/hal/emu/vtc_model.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;

namespace {

const regs::IpCore& core(const char* name)
{
    return *regs::findDesign("panohead")->findIpCore(name);
}

// CTA-861 1280x720p60.
const drivers::VtcTiming p720{1280, 110, 40, 220, 720, 5, 5, 20, 74250, true, true};

struct Rig {
    VirtualClock clock;
    EmuMemory memory{0x2000'0000, 16u << 20};
    VtcModel vtcModel{"vtc", core("vtc"), clock};
    ScanoutModel scanoutModel{"scanout", core("scanout"), memory};
    EmuMmioWindow vtcWindow{"vtc", 0x10000, 0x43c9'0000, vtcModel};
    EmuMmioWindow scanoutWindow{"scanout", 0x10000, 0x43ca'0000, scanoutModel};
    drivers::VtcDriver vtc{vtcWindow, clock};
    drivers::ScanoutDriver scanout{scanoutWindow};
    Rig()
    {
        vtcModel.onFrameStart([this](int w, int h) { scanoutModel.frameStart(w, h); });
    }
};

} // namespace

TEST_CASE("the VTC driver programs 720p60, locks and counts frames once started", "[vtc]")
{
    Rig rig;
    REQUIRE(rig.vtc.program(p720));
    CHECK(*rig.vtcModel.peek("H_TOTAL") == 1650);
    CHECK(*rig.vtcModel.peek("V_TOTAL") == 750);
    auto st = rig.vtc.status().value();
    CHECK(st.locked);
    CHECK_FALSE(st.enabled);
    REQUIRE(rig.vtc.start());
    rig.clock.advance(rig.vtcModel.framePeriod() * 5);
    CHECK(rig.vtc.status().value().frameCount == 5);
    REQUIRE(rig.vtc.stop());
    rig.clock.advance(rig.vtcModel.framePeriod() * 5);
    CHECK(rig.vtc.status().value().frameCount == 5);
}

TEST_CASE("a timing the synthesiser cannot lock to times out naming the clock", "[vtc]")
{
    Rig rig;
    auto bad = p720;
    bad.pixelClockKhz = 5000; // below the 10 MHz synthesiser range
    auto status = rig.vtc.program(bad);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::timeout);
    CHECK(status.error().message().find("5000 kHz") != std::string::npos);
}

TEST_CASE("the scan-out driver refuses misaligned buffers and short strides by field", "[scanout]")
{
    Rig rig;
    drivers::ScanoutConfig config;
    config.framebuffers = {0x2000'0020, 0x2010'0000};
    config.stride = 1280 * 4;
    config.width = 1280;
    auto misaligned = rig.scanout.configure(config);
    REQUIRE_FALSE(misaligned);
    CHECK(misaligned.error().message().find("FB_ADDR") != std::string::npos);
    config.framebuffers[0] = 0x2000'0000;
    config.stride = 1280 * 2;
    auto shortStride = rig.scanout.configure(config);
    REQUIRE_FALSE(shortStride);
    CHECK(shortStride.error().message().find("STRIDE") != std::string::npos);
}

TEST_CASE("frames scan out of the shown buffer; a buffer outside DDR underruns", "[scanout]")
{
    Rig rig;
    drivers::ScanoutConfig config;
    config.framebuffers = {0x2000'0000, 0x2040'0000};
    config.stride = 1280 * 4;
    config.width = 1280;
    REQUIRE(rig.scanout.configure(config));
    REQUIRE(rig.vtc.program(p720));
    REQUIRE(rig.scanout.start());
    REQUIRE(rig.vtc.start());
    rig.clock.advance(rig.vtcModel.framePeriod() * 2);
    auto st = rig.scanout.status().value();
    CHECK(st.active);
    CHECK(st.frameCount == 2);
    CHECK(st.underruns == 0);
    REQUIRE(rig.scanout.show(1));
    rig.clock.advance(rig.vtcModel.framePeriod());
    CHECK(rig.scanout.status().value().shown == 1);
    CHECK(rig.scanoutModel.captures().back().framebuffer == 1);
    // A buffer beyond the emulated DDR: every line underruns.
    config.framebuffers[1] = 0x4000'0000;
    REQUIRE(rig.scanout.configure(config));
    REQUIRE(rig.scanout.show(1));
    REQUIRE(rig.scanout.start());
    rig.clock.advance(rig.vtcModel.framePeriod() * 2);
    CHECK(rig.scanout.status().value().underruns == 720u * 2u);
    CHECK(rig.scanout.status().value().underruns == 0); // reading cleared it
    CHECK(rig.scanout.show(2).error().code() == Errc::invalid_argument);
}
