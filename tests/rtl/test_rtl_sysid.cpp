// The sysid core in RTL (fpga-bitstreams/panohead/rtl/sysid.sv), run under Verilator through
// the RTL HAL backend: the unchanged SysidDriver checks its identity, its register file
// answers like the emulator's RegisterFileModel (the golden model) over a seeded random
// sequence, and the frame-sync generator and interrupt follow the emulated head's rules.
#include "Vsysid.h"
#include "rtl_core.hpp"

#include "camhead/drivers/sysid.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/regs/panohead/sysid.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <memory>
#include <random>

using namespace camhead;
namespace sysid = regs::panohead::sysid;

namespace {

struct Rig : rtltest::RtlCore<Vsysid> {
    Rig() : RtlCore(regs::panohead::instance::sysid)
    {
        top->fsync_ext = 0;
        top->camrx_err = top->stitch_done = top->stitch_err = 0;
        top->scanout_vblank = top->scanout_underrun = top->sysmon_alarm = 0;
        window.reset();
    }
};

const regs::Design& panohead()
{
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design);
    return *design;
}

} // namespace

TEST_CASE("RTL sysid: the unchanged driver accepts the design identity")
{
    Rig rig;
    drivers::SysidDriver driver(rig.window);
    auto id = driver.check(panohead());
    REQUIRE(id);
    CHECK(id->designId == panohead().id);
    CHECK(id->version == panohead().version);
    CHECK(id->cameras() == panohead().capability("cameras"));
    CHECK(id->maxContributions() == panohead().capability("max_contributions"));
    CHECK(rig.read(sysid::FSYNC_PERIOD::offset) == sysid::FSYNC_PERIOD::reset);
}

TEST_CASE("RTL sysid: the register bank answers like the emulator's register file")
{
    Rig rig;
    const regs::IpCore* ip = panohead().findIpCore("sysid");
    REQUIRE(ip);
    hal::emu::RegisterFileModel model("sysid", *ip);
    std::mt19937 random(20261217);
    // Offsets of every register plus unmapped ones between and beyond them.
    std::vector<std::uint32_t> offsets;
    for (std::uint32_t offset = 0; offset < 0x48; offset += 4)
        offsets.push_back(offset);
    offsets.push_back(0xfffc);
    std::size_t writes = 0, refused = 0;
    for (int step = 0; step < 2000; ++step) {
        const std::uint32_t offset = offsets[random() % offsets.size()];
        if (random() % 2) {
            std::uint32_t value = static_cast<std::uint32_t>(random());
            // The generator would count and raise IRQ_STATUS by itself: the plain register
            // file has no generator, so it is kept stopped and never triggered here.
            if (offset == sysid::FSYNC_CTRL::offset)
                value &= ~(sysid::FSYNC_CTRL::ENABLE::mask | sysid::FSYNC_CTRL::TRIGGER::mask);
            const auto expected = model.mmioWrite(offset, value);
            const auto got = rig.window.write32(offset, value);
            INFO("step " << step << " write " << hex(value, 8) << " to " << hex(offset, 3));
            REQUIRE(bool(got) == bool(expected));
            ++writes;
            refused += got ? 0 : 1;
        } else {
            const auto expected = model.mmioRead(offset);
            const auto got = rig.window.read32(offset);
            INFO("step " << step << " read of " << hex(offset, 3));
            REQUIRE(bool(got) == bool(expected));
            if (got)
                CHECK(*got == *expected);
        }
    }
    CHECK(writes > 500);
    CHECK(refused > 50); // ro registers and unmapped offsets were tried
}

TEST_CASE("RTL sysid: the internal frame sync fires every FSYNC_PERIOD ticks and drives the pulse")
{
    Rig rig;
    constexpr std::uint32_t period = 200, pulse = 7;
    std::uint64_t high = 0, starts = 0;
    std::vector<std::uint64_t> startTicks;
    rig.window.onTick([&] {
        high += rig.top->fsync_out ? 1 : 0;
        starts += rig.top->frame_start ? 1 : 0;
        if (rig.top->frame_start)
            startTicks.push_back(rig.window.ticks());
    });
    rig.write(sysid::FSYNC_PERIOD::offset, period);
    rig.write(sysid::FSYNC_PULSE::offset, pulse);
    rig.write(sysid::IRQ_MASK::offset, sysid::IRQ_MASK::FRAME_SYNC::mask);
    rig.write(sysid::CTRL::offset, sysid::CTRL::IRQ_ENABLE::mask);
    CHECK_FALSE(rig.top->irq);
    rig.write(sysid::FSYNC_CTRL::offset, sysid::FSYNC_CTRL::ENABLE::mask);
    const std::uint64_t enabled = rig.window.ticks();
    rig.window.run(10 * period + 50);
    const std::uint32_t count = rig.read(sysid::FSYNC_COUNT::offset);
    const std::uint64_t elapsed = rig.window.ticks() - enabled;
    // The first trigger comes one period after ENABLE (as the emulated head schedules it);
    // the read itself takes a few ticks, so allow the one that may land inside it.
    CHECK(count >= (elapsed - 8) / period);
    CHECK(count <= elapsed / period);
    CHECK(count == 10);
    CHECK(starts == count);
    REQUIRE(startTicks.size() == count);
    CHECK(startTicks.front() - enabled <= period + 2); // ENABLE lands one tick after the write
    for (std::size_t i = 1; i < startTicks.size(); ++i)
        CHECK(startTicks[i] - startTicks[i - 1] == period);
    CHECK(high == std::uint64_t(count) * pulse);
    CHECK(rig.top->irq);
    CHECK(rig.read(sysid::IRQ_STATUS::offset) & sysid::IRQ_STATUS::FRAME_SYNC::mask);
    rig.write(sysid::IRQ_STATUS::offset, sysid::IRQ_STATUS::FRAME_SYNC::mask); // w1c
    CHECK_FALSE(rig.top->irq);
    rig.window.run(period);
    CHECK(rig.top->irq);
    // ACTIVE_LOW: the line idles high.
    rig.write(sysid::FSYNC_CTRL::offset,
              sysid::FSYNC_CTRL::ENABLE::mask | sysid::FSYNC_CTRL::POLARITY::make(1));
    high = 0;
    const std::uint64_t from = rig.window.ticks();
    rig.window.run(3 * period);
    const std::uint64_t span = rig.window.ticks() - from;
    CHECK(high >= span - 3 * pulse - 1);
}

TEST_CASE("RTL sysid: software and external triggers, soft reset")
{
    Rig rig;
    using Src = sysid::FSYNC_CTRL::SOURCE;
    rig.write(sysid::FSYNC_CTRL::offset, sysid::FSYNC_CTRL::ENABLE::mask | Src::make(Src::SOFTWARE));
    rig.window.run(5000); // no free-running trigger with SOURCE = SOFTWARE
    CHECK(rig.read(sysid::FSYNC_COUNT::offset) == 0);
    for (int i = 0; i < 3; ++i)
        rig.write(sysid::FSYNC_CTRL::offset, sysid::FSYNC_CTRL::ENABLE::mask |
                                                 Src::make(Src::SOFTWARE) |
                                                 sysid::FSYNC_CTRL::TRIGGER::mask);
    CHECK(rig.read(sysid::FSYNC_COUNT::offset) == 3);
    // TRIGGER is wo: it reads back as 0.
    CHECK((rig.read(sysid::FSYNC_CTRL::offset) & sysid::FSYNC_CTRL::TRIGGER::mask) == 0);

    rig.write(sysid::FSYNC_CTRL::offset, sysid::FSYNC_CTRL::ENABLE::mask | Src::make(Src::EXTERNAL));
    for (int edge = 0; edge < 4; ++edge) {
        rig.top->fsync_ext = 1;
        rig.window.run(5);
        rig.top->fsync_ext = 0;
        rig.window.run(5);
    }
    CHECK(rig.read(sysid::FSYNC_COUNT::offset) == 3 + 4);

    bool pulsed = false;
    rig.window.onTick([&] { pulsed = pulsed || rig.top->soft_reset; });
    rig.write(sysid::SCRATCH::offset, 0x5a5aa5a5);
    rig.write(sysid::CTRL::offset, sysid::CTRL::SOFT_RESET::mask);
    CHECK(pulsed);
    CHECK(rig.read(sysid::FSYNC_COUNT::offset) == 0);
    CHECK(rig.read(sysid::SCRATCH::offset) == 0x5a5aa5a5);
    CHECK((rig.read(sysid::CTRL::offset) & sysid::CTRL::SOFT_RESET::mask) == 0);
}

TEST_CASE("RTL sysid: interrupt sources of the other cores latch until cleared")
{
    Rig rig;
    rig.write(sysid::IRQ_MASK::offset, sysid::IRQ_MASK::STITCH_DONE::mask);
    rig.top->stitch_done = 1;
    rig.window.tick();
    rig.top->stitch_done = 0;
    rig.top->camrx_err = 1;
    rig.window.tick();
    rig.top->camrx_err = 0;
    rig.window.run(3);
    const std::uint32_t status = rig.read(sysid::IRQ_STATUS::offset);
    CHECK(status == (sysid::IRQ_STATUS::STITCH_DONE::mask | sysid::IRQ_STATUS::CAMRX_ERR::mask));
    CHECK_FALSE(rig.top->irq); // CTRL.IRQ_ENABLE is 0: latched, line low
    rig.write(sysid::CTRL::offset, sysid::CTRL::IRQ_ENABLE::mask);
    CHECK(rig.top->irq);
    rig.write(sysid::IRQ_STATUS::offset, sysid::IRQ_STATUS::STITCH_DONE::mask);
    CHECK_FALSE(rig.top->irq); // CAMRX_ERR is still latched, but masked
    CHECK(rig.read(sysid::IRQ_STATUS::offset) == sysid::IRQ_STATUS::CAMRX_ERR::mask);
}
