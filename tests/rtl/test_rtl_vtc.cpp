// The video timing controller in RTL (fpga-bitstreams/panohead/rtl/vtc.sv) under Verilator:
// its registers answer like the emulated VtcModel (the golden model) over a seeded random
// sequence, and the generated timing (sync widths, data enable, frame length, the switch to
// new timing at the next frame) is counted clock by clock.
#include "Vvtc.h"
#include "rtl_core.hpp"

#include "camhead/hal/emu/virtual_clock.hpp"
#include "camhead/hal/emu/vtc_model.hpp"
#include "camhead/regs/panohead/vtc.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <memory>
#include <random>

using namespace camhead;
namespace vtc = regs::panohead::vtc;

namespace {

struct Rig : rtltest::RtlCore<Vvtc> {
    Rig() : RtlCore(regs::panohead::instance::vtc)
    {
        top->pclk_locked = 1;
        // The pixel clock runs in step with aclk here (the synchronisers still work as on
        // a board, only with a known phase).
        window.onClock([this](bool level) { top->pclk = level ? 1 : 0; });
        window.reset();
    }
    void timing(std::uint32_t ha, std::uint32_t hf, std::uint32_t hs, std::uint32_t hb,
                std::uint32_t va, std::uint32_t vf, std::uint32_t vs, std::uint32_t vb)
    {
        const std::pair<std::uint32_t, std::uint32_t> regs[] = {
            {vtc::H_ACTIVE::offset, ha}, {vtc::H_FP::offset, hf}, {vtc::H_SYNC::offset, hs},
            {vtc::H_BP::offset, hb},     {vtc::V_ACTIVE::offset, va}, {vtc::V_FP::offset, vf},
            {vtc::V_SYNC::offset, vs},   {vtc::V_BP::offset, vb}};
        for (auto [offset, value] : regs)
            write(offset, value);
    }
};

// What the clock synthesiser does: it locks for a pixel clock of 10..600 MHz giving a refresh
// rate of 1..240 Hz (the emulated VtcModel folds this into STATUS.LOCKED).
bool synthesiserLocks(std::uint64_t khz, std::uint64_t hTotal, std::uint64_t vTotal)
{
    if (khz < 10'000 || khz > 600'000 || hTotal == 0 || vTotal == 0)
        return false;
    const double hz = double(khz) * 1e3 / double(hTotal * vTotal);
    return hz >= 1 && hz <= 240;
}

} // namespace

TEST_CASE("RTL vtc: registers, totals and LOCKED as the emulated VtcModel")
{
    Rig rig;
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design);
    hal::emu::VirtualClock clock;
    hal::emu::VtcModel model("vtc", *design->findIpCore("vtc"), clock);
    std::mt19937 random(4242);
    const std::uint32_t timingRegs[] = {vtc::H_ACTIVE::offset, vtc::H_FP::offset, vtc::H_SYNC::offset,
                                        vtc::H_BP::offset,     vtc::V_ACTIVE::offset, vtc::V_FP::offset,
                                        vtc::V_SYNC::offset,   vtc::V_BP::offset,
                                        vtc::PIXEL_CLOCK_KHZ::offset, vtc::POLARITY::offset};
    int lockedSeen = 0, unlockedSeen = 0;
    for (int step = 0; step < 400; ++step) {
        std::uint32_t offset = timingRegs[random() % std::size(timingRegs)];
        std::uint32_t value;
        if (step % 97 == 96) { // SOFT_RESET: every register back to 1080p60 in both
            offset = vtc::CTRL::offset;
            value = vtc::CTRL::SOFT_RESET::mask;
            REQUIRE(bool(model.mmioWrite(offset, value)) == bool(rig.window.write32(offset, value)));
            continue;
        }
        // Mostly plausible values (so the generator locks often), some zeros and wild words.
        switch (random() % 10) {
        case 0: value = 0; break;
        case 1: value = static_cast<std::uint32_t>(random()); break;
        default:
            value = offset == vtc::PIXEL_CLOCK_KHZ::offset
                        ? static_cast<std::uint32_t>(5'000 + random() % 600'000)
                        : static_cast<std::uint32_t>(1 + random() % 3000);
        }
        REQUIRE(bool(model.mmioWrite(offset, value)) == bool(rig.window.write32(offset, value)));
        rig.top->pclk_locked = synthesiserLocks(*model.peek("PIXEL_CLOCK_KHZ"), *model.peek("H_TOTAL"),
                                                *model.peek("V_TOTAL"));
        rig.window.run(3);
        for (std::uint32_t check = 0; check <= vtc::V_TOTAL::offset; check += 4) {
            INFO("step " << step << " after writing " << hex(value) << " to " << hex(offset, 3)
                         << ", read of " << hex(check, 3));
            auto expected = model.mmioRead(check);
            auto got = rig.window.read32(check);
            REQUIRE(bool(got) == bool(expected));
            if (check == vtc::STATUS::offset) {
                CHECK(vtc::STATUS::LOCKED::get(*got) == vtc::STATUS::LOCKED::get(*expected));
                (vtc::STATUS::LOCKED::get(*got) ? lockedSeen : unlockedSeen)++;
            } else {
                CHECK(*got == *expected);
            }
        }
    }
    CHECK(lockedSeen > 5);
    CHECK(unlockedSeen > 5);
    CHECK_FALSE(rig.window.write32(vtc::H_TOTAL::offset, 1)); // ro, as the model refuses it
}

TEST_CASE("RTL vtc: a small mode, counted clock by clock, and new timing at the next frame")
{
    Rig rig;
    rig.timing(16, 2, 3, 4, 8, 1, 2, 1); // 25 x 12 clocks a frame
    rig.write(vtc::PIXEL_CLOCK_KHZ::offset, 30'000);
    CHECK(rig.read(vtc::H_TOTAL::offset) == 25);
    CHECK(rig.read(vtc::V_TOTAL::offset) == 12);
    CHECK(vtc::STATUS::LOCKED::get(rig.read(vtc::STATUS::offset)));
    CHECK(vtc::STATUS::IN_VBLANK::get(rig.read(vtc::STATUS::offset))); // not running yet

    std::vector<std::uint64_t> sofs;
    std::uint64_t de = 0, hsyncHigh = 0, vsyncHigh = 0, hsyncRises = 0, vblankStarts = 0;
    bool lastHsync = false;
    rig.window.onTick([&] {
        if (rig.top->sof)
            sofs.push_back(rig.window.ticks());
        de += rig.top->de;
        hsyncHigh += rig.top->hsync;
        vsyncHigh += rig.top->vsync;
        hsyncRises += (rig.top->hsync && !lastHsync) ? 1 : 0;
        lastHsync = rig.top->hsync;
        vblankStarts += rig.top->vblank_start;
    });
    rig.write(vtc::CTRL::offset, vtc::CTRL::ENABLE::mask);
    rig.window.run(50);
    sofs.clear();
    de = hsyncHigh = vsyncHigh = hsyncRises = vblankStarts = 0;
    rig.window.run(10 * 300 + 5);
    REQUIRE(sofs.size() >= 10);
    for (std::size_t i = 1; i < sofs.size(); ++i)
        CHECK(sofs[i] - sofs[i - 1] == 300);
    const std::uint64_t frames = 10;
    // Over 10 frames and a few clocks: 16 x 8 active pixels a frame, 3-clock hsync on each
    // of 12 lines, 2 vsync lines of 25 clocks.
    CHECK(de >= frames * 128);
    CHECK(de <= (frames + 1) * 128);
    CHECK(hsyncRises >= frames * 12);
    CHECK(hsyncRises <= (frames + 1) * 12);
    CHECK(hsyncHigh >= hsyncRises * 3 - 3);
    CHECK(hsyncHigh <= hsyncRises * 3);
    CHECK(vsyncHigh % 50 <= 50);
    CHECK(vsyncHigh >= frames * 50);
    CHECK(vblankStarts >= frames);
    const std::uint32_t count = rig.read(vtc::FRAME_COUNT::offset);
    CHECK(count >= 10);

    // A change mid-frame applies from the next frame start on: 300-clock frames, then 19 x 12.
    sofs.clear();
    rig.window.run(150);
    rig.write(vtc::H_ACTIVE::offset, 10);
    rig.window.run(4 * 300);
    REQUIRE(sofs.size() >= 3);
    CHECK(sofs[1] - sofs[0] == 228);
    CHECK(sofs[2] - sofs[1] == 228);

    // Polarity 0: de is low while active.
    rig.write(vtc::POLARITY::offset, vtc::POLARITY::HSYNC::mask | vtc::POLARITY::VSYNC::mask);
    de = 0;
    rig.window.run(228 * 4);
    CHECK(de >= 4 * (228 - 80));
    // Disabled: FRAME_COUNT stops, IN_VBLANK reads 1.
    rig.write(vtc::CTRL::offset, 0);
    rig.window.run(20);
    const std::uint32_t stopped = rig.read(vtc::FRAME_COUNT::offset);
    rig.window.run(2000);
    CHECK(rig.read(vtc::FRAME_COUNT::offset) == stopped);
    CHECK(vtc::STATUS::IN_VBLANK::get(rig.read(vtc::STATUS::offset)));
}
