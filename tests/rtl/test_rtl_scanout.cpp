// The scan-out core in RTL (fpga-bitstreams/panohead/rtl/scanout.sv) under Verilator: frames
// read from a DDR model through its AXI4 read master (burst rules checked on every request,
// random read-data stalls and stream back-pressure) come out of its AXI4-Stream port byte for
// byte as the emulated ScanoutModel (the golden model) captures them, for every pixel format,
// with flips on vsync and unusable framebuffers counted as underruns like the model.
#include "Vscanout.h"
#include "rtl_core.hpp"

#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/scanout_model.hpp"
#include "camhead/regs/panohead/scanout.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <deque>
#include <memory>
#include <random>

using namespace camhead;
namespace so = regs::panohead::scanout;

namespace {

constexpr std::uint64_t kDdrBase = 0x10000000;
constexpr std::size_t kDdrSize = 1 << 20;

struct Burst {
    std::uint32_t address;
    unsigned beats;
};

struct Rig : rtltest::RtlCore<Vscanout> {
    hal::emu::EmuMemory ddr{kDdrBase, kDdrSize};
    std::mt19937 random{7};
    std::deque<Burst> bursts;
    unsigned beat = 0;
    std::vector<std::uint8_t> streamed; // bytes of the pixels taken, bpp each
    std::vector<std::uint64_t> userAt, lastAt;
    std::uint64_t pixels = 0;
    unsigned bpp = 3;
    std::vector<std::string> violations;

    Rig() : RtlCore(regs::panohead::instance::scanout)
    {
        top->frame_start = 0;
        top->in_vblank = 0;
        top->m_axi_arready = 0;
        top->m_axi_rvalid = 0;
        top->m_axis_tready = 0;
        window.onTick([this] { afterEdge(); });
        window.reset();
        auto fb = ddr.map(kDdrBase, kDdrSize);
        REQUIRE(fb);
        for (std::size_t i = 0; i < fb->size(); ++i)
            (*fb)[i] = static_cast<std::uint8_t>((i * 131 + (i >> 9) * 7) & 0xff);
    }

    // Runs after each rising edge: sample what was handshaken at the edge, then drive the
    // slave and sink inputs for the next one (the model is evaluated before the next edge).
    bool arTaken = false, rTaken = false, tTaken = false;
    void afterEdge()
    {
        if (arTaken) {
            const std::uint32_t address = ar.address;
            const unsigned beats = ar.beats;
            if (arSizeBurst != (3u << 2 | 1u))
                violations.push_back("burst size/type");
            if (beats > 16)
                violations.push_back("burst longer than 16 beats");
            if ((address & 7) != 0)
                violations.push_back("unaligned burst");
            if ((address >> 12) != ((address + beats * 8 - 1) >> 12))
                violations.push_back("burst crosses 4 KiB at " + hex(address));
            bursts.push_back({address, beats});
        }
        if (rTaken && ++beat == bursts.front().beats) {
            bursts.pop_front();
            beat = 0;
        }
        if (tTaken) {
            for (unsigned b = 0; b < bpp; ++b)
                streamed.push_back(static_cast<std::uint8_t>(tData >> (8 * b)));
            if (tUser)
                userAt.push_back(pixels);
            if (tLast)
                lastAt.push_back(pixels);
            ++pixels;
        }
        // next edge's inputs
        top->m_axi_arready = (random() % 4) != 0;
        top->m_axis_tready = (random() % 3) != 0;
        if (!bursts.empty() && (random() % 5) != 0) {
            const Burst& b = bursts.front();
            const std::uint64_t at = b.address + beat * 8u;
            auto word = ddr.map(at, 8);
            std::uint64_t value = 0;
            if (word)
                for (int i = 7; i >= 0; --i)
                    value = (value << 8) | (*word)[std::size_t(i)];
            top->m_axi_rdata = value;
            top->m_axi_rresp = word ? 0 : 2;
            top->m_axi_rlast = beat + 1 == b.beats;
            top->m_axi_rvalid = 1;
        } else {
            top->m_axi_rvalid = 0;
        }
        top->eval();
        arTaken = top->m_axi_arvalid && top->m_axi_arready;
        rTaken = top->m_axi_rvalid && top->m_axi_rready;
        tTaken = top->m_axis_tvalid && top->m_axis_tready;
        // What the edge will take: the values before it.
        ar = {top->m_axi_araddr, top->m_axi_arlen + 1u};
        arSizeBurst = unsigned(top->m_axi_arsize) << 2 | top->m_axi_arburst;
        tData = top->m_axis_tdata;
        tUser = top->m_axis_tuser;
        tLast = top->m_axis_tlast;
    }
    Burst ar{};
    unsigned arSizeBurst = 0;
    std::uint32_t tData = 0;
    bool tUser = false, tLast = false;

    void frameStart(int width, int height)
    {
        top->width = static_cast<std::uint16_t>(width);
        top->height = static_cast<std::uint16_t>(height);
        top->frame_start = 1;
        window.tick();
        top->frame_start = 0;
    }
};

// The same registers in the model and the RTL.
void both(Rig& rig, hal::emu::ScanoutModel& model, std::uint32_t offset, std::uint32_t value)
{
    REQUIRE(model.mmioWrite(offset, value));
    rig.write(offset, value);
}

} // namespace

TEST_CASE("RTL scanout: every pixel format streams the framebuffer as the model captures it")
{
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design);
    struct Case {
        std::uint32_t format;
        unsigned bpp;
        int width, height;
        std::uint32_t stride, offset;
    };
    // Widths whose lines end mid-beat, a line crossing a 4 KiB boundary, padding in the stride.
    const Case cases[] = {{so::FORMAT::PIXEL::RGB888, 3, 37, 5, 128, 0xfc0},
                          {so::FORMAT::PIXEL::XRGB8888, 4, 33, 4, 192, 0x40},
                          {so::FORMAT::PIXEL::YUYV, 2, 50, 6, 128, 0x1000},
                          {so::FORMAT::PIXEL::MONO8, 1, 61, 7, 64, 0x2fc0}};
    for (const Case& c : cases) {
        INFO("format " << c.format << " " << c.width << "x" << c.height);
        Rig rig;
        rig.bpp = c.bpp;
        hal::emu::ScanoutModel model("scanout", *design->findIpCore("scanout"), rig.ddr);
        model.setCaptureLimit(4);
        both(rig, model, so::FB_ADDR::offset(0), std::uint32_t(kDdrBase + c.offset));
        both(rig, model, so::FB_ADDR::offset(1), std::uint32_t(kDdrBase + 0x40000 + c.offset));
        both(rig, model, so::STRIDE::offset, c.stride);
        both(rig, model, so::FORMAT::offset, c.format);
        both(rig, model, so::CTRL::offset, so::CTRL::ENABLE::mask | so::CTRL::FLIP_ON_VSYNC::mask);
        for (int frame = 0; frame < 3; ++frame) {
            if (frame == 1) // a flip requested mid-frame applies at the next frame start
                both(rig, model, so::FB_INDEX::offset, 1);
            CHECK(rig.read(so::STATUS::offset) == *model.mmioRead(so::STATUS::offset));
            rig.streamed.clear();
            rig.userAt.clear();
            rig.lastAt.clear();
            rig.pixels = 0;
            model.frameStart(c.width, c.height);
            rig.frameStart(c.width, c.height);
            rig.window.run(std::uint64_t(c.width) * c.height * 12 + 400);
            REQUIRE(model.captures().size() == std::size_t(frame + 1));
            const auto& expected = model.captures().back();
            std::size_t firstDiff = 0;
            while (firstDiff < std::min(rig.streamed.size(), expected.bytes.size()) &&
                   rig.streamed[firstDiff] == expected.bytes[firstDiff])
                ++firstDiff;
            INFO("frame " << frame << ": streamed " << rig.streamed.size() << " bytes, model "
                          << expected.bytes.size() << ", first difference at byte " << firstDiff);
            CHECK(firstDiff == expected.bytes.size());
            CHECK(rig.streamed.size() == expected.bytes.size());
            REQUIRE(rig.userAt.size() == 1);
            CHECK(rig.userAt[0] == 0);
            REQUIRE(rig.lastAt.size() == std::size_t(c.height));
            for (int y = 0; y < c.height; ++y)
                CHECK(rig.lastAt[std::size_t(y)] == std::uint64_t(y + 1) * c.width - 1);
            for (std::uint32_t reg : {so::FRAME_COUNT::offset, so::LINE_COUNT::offset,
                                      so::STATUS::offset, so::UNDERRUN_COUNT::offset})
                CHECK(rig.read(reg) == *model.mmioRead(reg));
        }
        CHECK(rig.violations.empty());
        for (const auto& v : rig.violations)
            UNSCOPED_INFO(v);
    }
}

TEST_CASE("RTL scanout: unusable framebuffers count their lines as underruns, soft reset clears")
{
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design);
    Rig rig;
    hal::emu::ScanoutModel model("scanout", *design->findIpCore("scanout"), rig.ddr);
    both(rig, model, so::FB_ADDR::offset(0), std::uint32_t(kDdrBase + 0x20)); // not 64-aligned
    both(rig, model, so::STRIDE::offset, 128);
    both(rig, model, so::FORMAT::offset, so::FORMAT::PIXEL::RGB888);
    both(rig, model, so::CTRL::offset, so::CTRL::ENABLE::mask);
    for (auto [addr, stride, format] : {std::tuple{0x20u, 128u, 0u}, std::tuple{0u, 100u, 0u},
                                        std::tuple{0u, 64u, 0u}, std::tuple{0u, 128u, 7u}}) {
        both(rig, model, so::FB_ADDR::offset(0), std::uint32_t(kDdrBase + addr));
        both(rig, model, so::STRIDE::offset, stride);
        both(rig, model, so::FORMAT::offset, format);
        model.frameStart(30, 9);
        rig.frameStart(30, 9);
        rig.window.run(200);
        CHECK(rig.pixels == 0);
        CHECK(rig.read(so::FRAME_COUNT::offset) == *model.mmioRead(so::FRAME_COUNT::offset));
    }
    const std::uint32_t underruns = rig.read(so::UNDERRUN_COUNT::offset);
    CHECK(underruns == *model.mmioRead(so::UNDERRUN_COUNT::offset));
    CHECK(underruns == 4 * 9);
    CHECK(rig.read(so::UNDERRUN_COUNT::offset) == 0); // read-clear
    both(rig, model, so::CTRL::offset, so::CTRL::SOFT_RESET::mask);
    for (std::uint32_t offset = 0; offset <= so::FRAME_COUNT::offset; offset += 4)
        CHECK(rig.read(offset) == *model.mmioRead(offset));
}
