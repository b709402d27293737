// The stitcher in RTL (fpga-bitstreams/panohead/rtl/stitcher.sv) under Verilator against the
// golden model (hal/emu StitcherModel) on the same DDR contents: the whole DDR (framebuffers
// and everything around them) compared byte for byte after every frame, and every register
// but PERF_CYCLES (real cycles in RTL, an estimate in the model). LUTs from the LUT builder
// on the ring8 rig and random LUTs (empty slots, positions beyond the source edge, random
// weights and gains), K = 1..4, bilinear and nearest, RGB888 / XRGB8888 / MONO8, tone map
// on (CLIP) and off, gamma on and off, with random stalls on the read port (ARREADY, a
// latency, RVALID gaps) and the write port (AWREADY, WREADY, response delay), burst rules
// checked on both. Every error path the model reports, with the model's ERR_CODE, STATUS,
// IRQ_STATUS and LUT_CRC_COMPUTED; the HDR merge (response table or linear, HAT/SAT/FLAT,
// per-camera inverse exposures, saturating radiance), the REINHARD and LOG tone maps in random
// scenes (LOG also with scales and whites that reach every exponent of its log2, up to the
// 2^40 radiance cap); the adaptive Gaussian range term (GAUSSIAN, sigma_r > 0, bit 38 on a random
// subset of pixels) in random scenes and on ring8 LUTs built with the adaptive option, and
// its ROM (stitcher_range_rom.sv) entry for entry against the model's formula, the gamma
// and LOG mantissa ROMs likewise; what the core does not implement (OUT_WIDTH above its line
// buffer) stops with BAD_GEOMETRY and writes nothing.
#include "Vstitcher.h"
#include "rtl_core.hpp"

#include "camhead/board/ddr.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/hal/event.hpp"
#include "camhead/hal/rtl/axi4_read_slave.hpp"
#include "camhead/hal/rtl/axi4_write_slave.hpp"
#include "camhead/hal/rtl/ddr_model.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/regs/lut_format.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <memory>
#include <optional>
#include <random>

using namespace camhead;
namespace st = regs::panohead::stitcher;
namespace hdr = lutfmt::header;

namespace {

constexpr std::uint64_t kDdrBase = 0x10000000;

const regs::IpCore& stitcherIp()
{
    const regs::Design* design = regs::findDesign("panohead");
    REQUIRE(design);
    const regs::IpCore* ip = design->findIpCore("stitcher");
    REQUIRE(ip);
    return *ip;
}

struct Stalls {
    unsigned arStall = 0, latency = 0, rGaps = 0; // read port
    unsigned awStall = 0, wStall = 0, bDelay = 0; // write port
};
constexpr Stalls kBusy{25, 6, 25, 25, 25, 6};

// The core's irq line as the driver's event source: runs the clock until it is high.
class IrqLine final : public hal::EventSource {
public:
    IrqLine(hal::rtl::AxiLiteWindow<Vstitcher>& window, Vstitcher& top)
        : EventSource("stitcher irq"), window_(window), top_(top)
    {
    }
    Status enable() override { return ok(); }
    Result<std::uint32_t> wait(hal::Nanos) override
    {
        for (std::uint64_t tick = 0; tick < kMaxTicks; ++tick) {
            if (top_.irq)
                return ++events_;
            window_.tick();
        }
        return fail(Errc::timeout, "stitcher irq: not raised within " + std::to_string(kMaxTicks) +
                                       " ticks (FSM state " + hex(unsigned(top_.dbg_state), 4) + ")");
    }

private:
    static constexpr std::uint64_t kMaxTicks = 40'000'000; // a 256x128 frame at K = 2 takes ~5 M
    hal::rtl::AxiLiteWindow<Vstitcher>& window_;
    Vstitcher& top_;
    std::uint32_t events_ = 0;
};

struct Rig : rtltest::RtlCore<Vstitcher> {
    hal::emu::EmuMemory ddr;
    std::function<void(std::uint64_t)> onRead; // optional: every 8-byte word the read port answers
    std::unique_ptr<hal::rtl::DdrModel> ddrModel; // optional: attachDdr()
    std::array<std::uint64_t, 64> stateCycles{}; // clock edges spent in each FSM state (dbg_state[5:0])
    hal::rtl::Axi4ReadSlave<Vstitcher> reader;
    hal::rtl::Axi4WriteSlave<Vstitcher> writer;
    IrqLine irq{window, *top};

    Rig(std::size_t ddrSize, const Stalls& stalls, std::uint32_t seed)
        : RtlCore(regs::panohead::instance::stitcher), ddr(kDdrBase, ddrSize),
          reader(*top,
                 [this, read = rtltest::ddrReader(ddr)](std::uint64_t address) {
                     if (onRead)
                         onRead(address);
                     return read(address);
                 },
                 seed),
          writer(*top, rtltest::ddrWriter(ddr), seed + 1)
    {
        reader.setStalls(stalls.arStall, stalls.latency, stalls.rGaps);
        writer.setStalls(stalls.awStall, stalls.wStall, stalls.bDelay);
        window.onTick([this] {
            ++stateCycles[top->dbg_state & 63u];
            if (ddrModel)
                ddrModel->step();
            reader.afterEdge();
            writer.afterEdge();
        });
        window.reset();
    }

    // Both ports served through one DDR model of `timing` from now on.
    hal::rtl::DdrModel& attachDdr(const hal::rtl::DdrTiming& timing)
    {
        ddrModel = std::make_unique<hal::rtl::DdrModel>(timing);
        reader.attach(ddrModel.get());
        writer.attach(ddrModel.get());
        return *ddrModel;
    }
};

struct Golden {
    hal::emu::EmuMemory ddr;
    int irqs = 0;
    hal::emu::StitcherModel model;
    explicit Golden(std::size_t ddrSize)
        : ddr(kDdrBase, ddrSize), model("stitcher", stitcherIp(), ddr, 4, [this] { ++irqs; })
    {
    }
};

std::span<std::uint8_t> whole(hal::emu::EmuMemory& memory)
{
    auto bytes = memory.map(memory.busBase(), memory.size());
    REQUIRE(bytes);
    return *bytes;
}

void put(std::span<std::uint8_t> at, std::uint64_t bus, std::span<const std::uint8_t> bytes, hal::emu::EmuMemory& memory)
{
    (void)at;
    auto target = memory.map(bus, bytes.size());
    REQUIRE(target);
    std::memcpy(target->data(), bytes.data(), bytes.size());
}

// Both DDRs hold the same bytes at the start of a frame.
void sameContents(Rig& rig, Golden& golden)
{
    auto a = whole(rig.ddr), b = whole(golden.ddr);
    std::memcpy(a.data(), b.data(), b.size());
}

// First differing byte of the two DDRs (size when equal).
std::size_t firstDifference(Rig& rig, Golden& golden)
{
    auto a = whole(rig.ddr), b = whole(golden.ddr);
    if (std::memcmp(a.data(), b.data(), a.size()) == 0)
        return a.size();
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i] != b[i])
            return i;
    return a.size();
}

// Every register read on both (PERF_CYCLES: real cycles in RTL, the model's estimate).
void sameRegisters(Rig& rig, Golden& golden)
{
    for (const regs::Register& reg : stitcherIp().registers) {
        if (reg.offset == st::PERF_CYCLES::offset)
            continue;
        INFO("register " << reg.name);
        const auto got = rig.window.read32(reg.offset);
        const auto expected = golden.model.mmioRead(reg.offset);
        REQUIRE(bool(got) == bool(expected));
        if (got)
            CHECK(hex(*got, 8) == hex(*expected, 8));
    }
}

void both(Rig& rig, Golden& golden, std::uint32_t offset, std::uint32_t value)
{
    REQUIRE(golden.model.mmioWrite(offset, value));
    rig.write(offset, value);
}

// CTRL with START on both; the RTL runs until its irq line (IRQ_ENABLE set by the caller).
void startBoth(Rig& rig, Golden& golden, std::uint32_t ctrl)
{
    both(rig, golden, st::IRQ_STATUS::offset, 0xffffffffu);
    both(rig, golden, st::CTRL::offset, ctrl | st::CTRL::START::mask);
    auto waited = rig.irq.wait(hal::Nanos(0));
    INFO((waited ? std::string() : waited.error().message()));
    INFO("write port: " << rig.writer.bursts() << " bursts, " << rig.writer.beats() << " beats, idle "
                        << rig.writer.idle() << "; read port: " << rig.reader.bursts() << " bursts; bvalid "
                        << int(rig.top->m_axi_bvalid) << " bready " << int(rig.top->m_axi_bready) << " wvalid "
                        << int(rig.top->m_axi_wvalid) << " wready " << int(rig.top->m_axi_wready) << " awvalid " << int(rig.top->m_axi_awvalid));
    for (const auto& v : rig.writer.violations())
        INFO(v);
    REQUIRE(waited);
}

void put16(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint64_t value, int size)
{
    for (int i = 0; i < size; ++i)
        bytes[at + std::size_t(i)] = static_cast<std::uint8_t>(value >> (8 * i));
}

// A version-1 LUT file (lut-format.md) around `entries` (W x H x K words).
std::vector<std::uint8_t> lutFile(unsigned width, unsigned height, unsigned k, unsigned cameras,
                                  const std::vector<std::uint64_t>& entries, unsigned sigmaR = 0)
{
    const std::size_t header = (128 + 32 * cameras + 63) / 64 * 64;
    std::vector<std::uint8_t> lut(header + entries.size() * 8, 0);
    put16(lut, 0, lutfmt::MAGIC, 4);
    put16(lut, 4, lutfmt::VERSION, 2);
    put16(lut, 6, header, 2);
    put16(lut, 8, width, 4);
    put16(lut, 12, height, 4);
    lut[16] = std::uint8_t(k);
    lut[17] = std::uint8_t(cameras);
    lut[20] = 8;
    lut[21] = 4;
    lut[22] = 14;
    lut[23] = 8;
    put16(lut, 24, entries.size() * 8, 4);
    put16(lut, 44, sigmaR, 2);
    for (std::size_t i = 0; i < entries.size(); ++i)
        put16(lut, header + i * 8, entries[i], 8);
    put16(lut, 28, crc32(std::span<const std::uint8_t>(lut).subspan(header)), 4);
    return lut;
}

std::uint64_t entry(unsigned x, unsigned y, unsigned camera, unsigned weight, unsigned gain)
{
    return std::uint64_t(x) | std::uint64_t(y) << 16 | std::uint64_t(camera) << 32 |
           std::uint64_t(weight) << 39 | std::uint64_t(gain) << 54;
}

// A random frame setup programmed directly (every register the driver does not reach).
struct Scene {
    unsigned width = 0, height = 0, k = 1, cameras = 1;
    unsigned camW = 0, camH = 0, camStride = 0;
    std::vector<std::uint64_t> entries;
    std::vector<std::uint8_t> lut;
    std::uint64_t lutAddr = 0, camAddr[8] = {}, outAddr[2] = {};
    std::uint32_t outStride = 0, format = 0, levels = 0, white = 0x10000, scale = 0x10000, tonemapCtrl = 0;
    std::uint32_t ctrl = 0, clip = 0, hdrCtrl = 0;
    std::uint32_t invExposure[8] = {};
};

unsigned bytesPerPixel(std::uint32_t format)
{
    return format == st::OUT_FORMAT::PIXEL::XRGB8888 ? 4 : format == st::OUT_FORMAT::PIXEL::MONO8 ? 1 : 3;
}

Scene randomScene(std::mt19937& random, std::size_t ddrSize)
{
    Scene s;
    auto pick = [&](unsigned lo, unsigned hi) { return lo + unsigned(random() % (hi - lo + 1)); };
    s.width = pick(1, 37);
    s.height = pick(1, 9);
    s.k = pick(1, 4);
    s.cameras = pick(1, 8);
    s.camW = pick(1, 45);
    s.camH = pick(1, 30);
    s.camStride = (s.camW * 6 + pick(0, 70)) & ~1u;
    s.camStride = std::max(s.camStride, s.camW * 6);
    for (unsigned i = 0; i < s.width * s.height * s.k; ++i) {
        const unsigned kind = pick(0, 19);
        const unsigned camera = kind == 0 ? 63 : pick(0, s.cameras - 1);
        auto position = [&](unsigned size) {
            const unsigned roll = pick(0, 19);
            return roll == 0 ? 0xffffu : roll == 1 ? size * 16 + pick(0, 40) : pick(0, (size - 1) * 16);
        };
        const unsigned weight = pick(0, 5) == 0 ? 16384 : pick(0, 32767);
        const unsigned gain = pick(0, 5) == 0 ? 256 : pick(0, 1023);
        s.entries.push_back(entry(position(s.camW), position(s.camH), camera, weight, gain) |
                            (std::uint64_t(pick(0, 1)) << 38));
    }
    s.lut = lutFile(s.width, s.height, s.k, s.cameras, s.entries);
    // LUT 64 bytes below a 4 KiB boundary: its bursts split there
    s.lutAddr = kDdrBase + 0x1000 - 64 + 0x1000 * pick(0, 3);
    std::uint64_t next = kDdrBase + 0x80000;
    for (unsigned c = 0; c < 8; ++c) {
        s.camAddr[c] = next + pick(0, 3) * 2;
        next += (std::uint64_t(s.camStride) * s.camH + 4095) / 4096 * 4096 + 4096;
    }
    s.format = std::array<std::uint32_t, 3>{st::OUT_FORMAT::PIXEL::RGB888, st::OUT_FORMAT::PIXEL::XRGB8888,
                                            st::OUT_FORMAT::PIXEL::MONO8}[random() % 3];
    s.outStride = (s.width * bytesPerPixel(s.format) + 63) / 64 * 64 + 64 * pick(0, 1);
    s.outAddr[0] = next + 64 * pick(0, 70);
    s.outAddr[1] = s.outAddr[0] + std::uint64_t(s.outStride) * s.height + 64 * pick(0, 70);
    REQUIRE(s.outAddr[1] + std::uint64_t(s.outStride) * s.height < kDdrBase + ddrSize);
    const unsigned bits = pick(8, 12);
    const unsigned black = pick(0, 4) == 0 ? 0 : pick(0, (1u << bits) - 2);
    s.levels = st::SOURCE_LEVELS::BLACK::make(black) | st::SOURCE_LEVELS::BITS::make(bits);
    s.white = pick(0, 3) == 0 ? 0x10000 : pick(0, 9) == 0 ? pick(0, 2) : pick(0x100, 0x80000);
    s.scale = pick(0, 3) == 0 ? 0x10000 : pick(0x100, 0x40000);
    s.tonemapCtrl = st::TONEMAP_CTRL::GAMMA_ENABLE::make(pick(0, 1)) |
                    st::TONEMAP_CTRL::OPERATOR::make(std::array<unsigned, 4>{st::TONEMAP_CTRL::OPERATOR::REINHARD,
                                                                             st::TONEMAP_CTRL::OPERATOR::LOG,
                                                                             st::TONEMAP_CTRL::OPERATOR::CLIP,
                                                                             st::TONEMAP_CTRL::OPERATOR::CLIP}[pick(0, 3)]);
    s.ctrl = st::CTRL::BILINEAR::make(pick(0, 2) != 0) | st::CTRL::TONEMAP_ENABLE::make(pick(0, 1)) |
             st::CTRL::BLEND::make(pick(0, 2));
    s.clip = st::HDR_CLIP::LOW::make(pick(0, 200)) | st::HDR_CLIP::HIGH::make(pick(500, 4095));
    // HDR merge in two of five scenes: response table or linear, every weight mode
    if (pick(0, 4) < 2)
        s.ctrl |= st::CTRL::HDR_ENABLE::mask;
    s.hdrCtrl = st::HDR_CTRL::RESPONSE_ENABLE::make(pick(0, 1)) | st::HDR_CTRL::WEIGHT::make(pick(0, 2));
    for (auto& e : s.invExposure)
        e = pick(0, 9) == 0 ? 0xffffffffu : pick(0x100, 0x80000);
    return s;
}

// Sources (random codes: mostly within the bit depth, some up to 16 bits), LUT and
// framebuffer guard bytes into the golden DDR, then the same into the RTL's.
void loadScene(Rig& rig, Golden& golden, const Scene& s, std::mt19937& random)
{
    auto ddr = whole(golden.ddr);
    for (std::size_t i = 0; i < ddr.size(); i += 4096)
        ddr[i] = static_cast<std::uint8_t>(random());
    const unsigned bits = st::SOURCE_LEVELS::BITS::get(s.levels);
    for (unsigned c = 0; c < 8; ++c) {
        auto frame = golden.ddr.map(s.camAddr[c], std::size_t(s.camStride) * s.camH);
        REQUIRE(frame);
        for (std::size_t i = 0; i + 1 < frame->size(); i += 2) {
            const unsigned roll = unsigned(random() % 16);
            const unsigned v = roll == 0 ? unsigned(random() & 0xffff) : unsigned(random() % (1u << bits));
            (*frame)[i] = std::uint8_t(v);
            (*frame)[i + 1] = std::uint8_t(v >> 8);
        }
    }
    for (unsigned b = 0; b < 2; ++b) {
        auto fb = golden.ddr.map(s.outAddr[b], std::size_t(s.outStride) * s.height);
        REQUIRE(fb);
        for (auto& byte : *fb)
            byte = std::uint8_t(random());
    }
    put({}, s.lutAddr, s.lut, golden.ddr);
    sameContents(rig, golden);
}

void programScene(Rig& rig, Golden& golden, const Scene& s)
{
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::LUT_ADDR_LO::offset, std::uint32_t(s.lutAddr)},
        {st::LUT_ADDR_HI::offset, 0},
        {st::LUT_SIZE::offset, std::uint32_t(s.lut.size())},
        {st::LUT_CRC_EXPECTED::offset, hdr::ENTRIES_CRC::read(s.lut)},
        {st::LUT_K::offset, s.k},
        {st::CAM_STRIDE::offset, s.camStride},
        {st::CAM_SIZE::offset, st::CAM_SIZE::WIDTH::make(s.camW) | st::CAM_SIZE::HEIGHT::make(s.camH)},
        {st::SOURCE_LEVELS::offset, s.levels},
        {st::OUT_WIDTH::offset, s.width},
        {st::OUT_HEIGHT::offset, s.height},
        {st::OUT_ADDR::offset(0), std::uint32_t(s.outAddr[0])},
        {st::OUT_ADDR::offset(1), std::uint32_t(s.outAddr[1])},
        {st::OUT_STRIDE::offset, s.outStride},
        {st::OUT_INDEX::offset, st::OUT_INDEX::AUTO_FLIP::mask},
        {st::OUT_FORMAT::offset, s.format},
        {st::TONEMAP_CTRL::offset, s.tonemapCtrl},
        {st::TONEMAP_SCALE::offset, s.scale},
        {st::TONEMAP_WHITE::offset, s.white},
        {st::MB_CTRL::offset, st::MB_CTRL::LEVELS::make(4)}, // off (the RTL core has no multi-band path)
        {st::HDR_CLIP::offset, s.clip},
        {st::HDR_CTRL::offset, s.hdrCtrl},
        {st::IRQ_ENABLE::offset, st::IRQ_ENABLE::DONE::mask | st::IRQ_ENABLE::ERROR::mask},
    };
    for (const auto& [offset, value] : writes)
        both(rig, golden, offset, value);
    for (unsigned c = 0; c < 8; ++c) {
        both(rig, golden, st::CAM_BASE::offset(c), std::uint32_t(s.camAddr[c]));
        both(rig, golden, st::HDR_INV_EXPOSURE::offset(c), s.invExposure[c]);
    }
}

// A random inverse response table (u8.24, some entries large enough to saturate the
// radiance) through RESPONSE_INDEX / RESPONSE_DATA on both.
void loadResponse(Rig& rig, Golden& golden, std::mt19937& random)
{
    both(rig, golden, st::RESPONSE_INDEX::offset, 0);
    for (unsigned z = 0; z < 4096; ++z) {
        const std::uint32_t value = random() % 16 == 0 ? std::uint32_t(random()) : z * 4096u + unsigned(random() % 4096);
        both(rig, golden, st::RESPONSE_DATA::offset, value);
    }
    CHECK(rig.read(st::RESPONSE_INDEX::offset) == 0); // wrapped after 4096 writes
}

void compareFrame(Rig& rig, Golden& golden)
{
    const std::size_t at = firstDifference(rig, golden);
    INFO("model: " << golden.model.lastError());
    CHECK(hex(kDdrBase + at, 8) == hex(kDdrBase + rig.ddr.size(), 8));
    sameRegisters(rig, golden);
    std::string violations;
    for (const auto& v : rig.reader.violations())
        violations += "read port: " + v + "\n";
    for (const auto& v : rig.writer.violations())
        violations += "write port: " + v + "\n";
    INFO(violations);
    CHECK(rig.reader.violations().empty());
    CHECK(rig.writer.violations().empty());
}

constexpr std::size_t kSmallDdr = 4 << 20;

} // namespace

TEST_CASE("RTL stitcher: registers answer like the register map", "[rtl][stitcher]")
{
    Rig rig(kSmallDdr, {}, 3);
    Golden golden(kSmallDdr);
    const regs::IpCore& ip = stitcherIp();
    for (const regs::Register& reg : ip.registers) {
        INFO(reg.name);
        const auto got = rig.window.read32(reg.offset);
        const auto expected = golden.model.mmioRead(reg.offset);
        REQUIRE(bool(got) == bool(expected));
        if (got) {
            CHECK(*got == *expected);
            if (reg.access != regs::Access::wo)
                CHECK(*got == reg.reset);
        }
    }
    std::vector<std::uint32_t> offsets;
    for (const regs::Register& reg : ip.registers)
        offsets.push_back(reg.offset);
    for (std::uint32_t unmapped : {0x014u, 0x038u, 0x08cu, 0x104u, 0x200u, 0xfffcu})
        offsets.push_back(unmapped);
    // START and SOFT_RESET are the frames' (below); RESPONSE_DATA auto-increments RESPONSE_INDEX
    // in both.
    const auto walk = rtltest::walkRegisters(rig.window, golden.model, offsets, 3000, 20261217,
                                             [](std::uint32_t offset, std::uint32_t value) {
                                                 return offset == st::CTRL::offset
                                                            ? value & ~(st::CTRL::START::mask | st::CTRL::SOFT_RESET::mask)
                                                            : value;
                                             });
    CHECK(walk.writes > 1000);
    CHECK(walk.refused > 100);
    // SOFT_RESET: every register back to its reset value, like the model
    both(rig, golden, st::CTRL::offset, st::CTRL::SOFT_RESET::mask);
    sameRegisters(rig, golden);
    for (const regs::Register& reg : ip.registers)
        if (reg.access != regs::Access::wo) {
            INFO(reg.name);
            CHECK(rig.read(reg.offset) == reg.reset);
        }
}

TEST_CASE("RTL stitcher: random LUTs and configurations, byte for byte as the model", "[rtl][stitcher]")
{
    const bool stalled = GENERATE(false, true);
    std::mt19937 random(stalled ? 77 : 41);
    Rig rig(kSmallDdr, stalled ? kBusy : Stalls{}, 9);
    Golden golden(kSmallDdr);
    loadResponse(rig, golden, random);
    std::uint64_t contributions = 0;
    int frames = 0;
    int hdrFrames = 0;
    for (int round = 0; round < 20; ++round) {
        const Scene s = randomScene(random, kSmallDdr);
        INFO("round " << round << ": " << s.width << "x" << s.height << " K=" << s.k << " cameras " << s.cameras
                      << " source " << s.camW << "x" << s.camH << " stride " << s.camStride << " format " << s.format
                      << " ctrl " << hex(s.ctrl, 2) << " levels " << hex(s.levels, 8));
        loadScene(rig, golden, s, random);
        programScene(rig, golden, s);
        // a second frame of the same LUT goes to the other framebuffer (AUTO_FLIP)
        for (int frame = 0; frame < (round % 4 == 0 ? 2 : 1); ++frame) {
            startBoth(rig, golden, s.ctrl);
            REQUIRE(golden.model.lastError().empty());
            CHECK(rig.top->irq == 1);
            compareFrame(rig, golden);
            ++frames;
            hdrFrames += st::CTRL::HDR_ENABLE::get(s.ctrl) ? 1 : 0;
        }
        contributions += s.entries.size();
    }
    CHECK(golden.irqs == frames);
    CHECK(hdrFrames >= 4);
    CHECK(contributions > 500);
}

namespace {

// The ring8 rig's eight 1640x1232 RGB48 sources (smooth 10-bit content with noise) and two
// RGB888 framebuffers in both DDRs, and the unchanged driver on each side; a Width x Height
// panorama (Ring8: 64x32).
template <int Width, int Height> struct Ring8Of {
    static constexpr int W = Width, H = Height;
    calib::Rig rig8 = *calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/ring8-imx219.json",
                                      calib::RigFormat::camhead);
    int camW = rig8.cameras[0].width, camH = rig8.cameras[0].height;
    std::uint32_t camStride = (std::uint32_t(camW) * 6 + 63) / 64 * 64;
    std::size_t frameBytes = std::size_t(camStride) * std::size_t(camH);
    std::size_t ddrSize = frameBytes * 8 + (8 << 20);
    Rig rig;
    Golden golden{ddrSize};
    hal::emu::EmuDmaAllocator rtlDma{rig.ddr}, modelDma{golden.ddr};
    hal::emu::EmuMmioWindow modelWindow{"stitcher", 0x10000, regs::panohead::instance::stitcher.base, golden.model};
    drivers::StitcherDriver rtlDriver{rig.window, &rig.irq, rtlDma}, modelDriver{modelWindow, nullptr, modelDma};
    std::vector<std::uint64_t> sources;
    std::vector<std::unique_ptr<hal::DmaBuffer>> buffers;
    drivers::StitcherOutput rtlOut, modelOut;
    std::vector<std::uint8_t> lastLut; // the file load() gave both drivers

    explicit Ring8Of(const Stalls& stalls) : rig(ddrSize, stalls, 21)
    {
        std::mt19937 random(5);
        for (std::size_t c = 0; c < rig8.cameras.size(); ++c) {
            auto a = rtlDma.allocate(frameBytes, "src");
            auto b = modelDma.allocate(frameBytes, "src");
            REQUIRE(a);
            REQUIRE(b);
            REQUIRE((*a)->busAddress() == (*b)->busAddress());
            std::uint8_t* p = (*b)->cpu();
            for (int y = 0; y < camH; ++y)
                for (int x = 0; x < camW * 3; ++x) {
                    const unsigned v = unsigned(64 + ((x / 3 * 7 + y * 3 + int(c) * 100) % 900) + random() % 50);
                    p[std::size_t(y) * camStride + std::size_t(x) * 2] = std::uint8_t(v);
                    p[std::size_t(y) * camStride + std::size_t(x) * 2 + 1] = std::uint8_t(v >> 8);
                }
            sources.push_back((*b)->busAddress());
            buffers.push_back(std::move(*a));
            buffers.push_back(std::move(*b));
        }
        const std::uint32_t fbStride = drivers::StitcherDriver::framebufferStride(W);
        for (int i = 0; i < 2; ++i) {
            auto a = rtlDma.allocate(fbStride * H, "fb"), b = modelDma.allocate(fbStride * H, "fb");
            REQUIRE(a);
            REQUIRE(b);
            rtlOut.framebuffers[std::size_t(i)] = a->get();
            modelOut.framebuffers[std::size_t(i)] = b->get();
            buffers.push_back(std::move(*a));
            buffers.push_back(std::move(*b));
        }
    }

    // A LUT of K contributions from the LUT builder (nearest at K = 1, feather at 2, plain
    // Gaussian above), loaded and configured through both drivers.
    // With `adaptive`: Gaussian at every K with the builder's default sigma_r (1/30) and
    // confidence threshold (0.9), so the LUT carries sigma_r and range bits.
    std::size_t load(int k, bool adaptive = false)
    {
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, W, H));
        REQUIRE(grid);
        lut::BuildOptions options;
        options.k = k;
        options.blend = adaptive ? lut::BlendMode::gaussian
                        : k == 1 ? lut::BlendMode::nearest
                        : k == 2 ? lut::BlendMode::feather
                                 : lut::BlendMode::gaussian;
        if (!adaptive)
            options.sigmaR = 0;
        auto built = lut::buildLut(rig8, *grid, options);
        REQUIRE(built);
        auto bytes = lut::serializeLut(built->lut);
        REQUIRE(bytes);
        lastLut = *bytes;
        sameContents(rig, golden);
        const drivers::StitcherSources src{camW, camH, camStride, 64, 10};
        REQUIRE(rtlDriver.loadLut(*bytes, 4));
        REQUIRE(modelDriver.loadLut(*bytes, 4));
        REQUIRE(rtlDriver.configureSources(src));
        REQUIRE(modelDriver.configureSources(src));
        REQUIRE(rtlDriver.configureOutput(rtlOut));
        REQUIRE(modelDriver.configureOutput(modelOut));
        return bytes->size();
    }

    // The driver's frame (bilinear, CLIP at white 1.0, sRGB) on both, compared.
    void driverFrame()
    {
        const auto m = modelDriver.stitch(sources, hal::Nanos(0));
        REQUIRE(m);
        const auto r = rtlDriver.stitch(sources, hal::Nanos(0));
        REQUIRE(r);
        CHECK(rtlDriver.lastFramebuffer() == modelDriver.lastFramebuffer());
        compareFrame(rig, golden);
    }
};
using Ring8 = Ring8Of<64, 32>;

} // namespace

TEST_CASE("RTL stitcher: the unchanged driver on LUTs of the ring8 rig, K = 1..4", "[rtl][stitcher]")
{
    Ring8 ring(kBusy);
    Rig& rig = ring.rig;
    Golden& golden = ring.golden;
    for (int k = 1; k <= 4; ++k) {
        ring.load(k);
        // twice: both framebuffers (AUTO_FLIP)
        for (int frame = 0; frame < 2; ++frame) {
            INFO("K=" << k << " driver frame " << frame);
            ring.driverFrame();
        }
        // what the driver does not set: nearest, the other formats, no tone map or gamma
        for (std::uint32_t variant = 0; variant < 4; ++variant) {
            INFO("K=" << k << " variant " << variant);
            const std::uint32_t format = variant == 1 ? st::OUT_FORMAT::PIXEL::XRGB8888
                                         : variant == 2 ? st::OUT_FORMAT::PIXEL::MONO8
                                                        : st::OUT_FORMAT::PIXEL::RGB888;
            if (variant == 1) // XRGB8888 needs a wider stride than the driver's (the buffers have room)
                both(rig, golden, st::OUT_STRIDE::offset, (Ring8::W * 4 + 63) / 64 * 64);
            both(rig, golden, st::OUT_FORMAT::offset, format);
            both(rig, golden, st::TONEMAP_CTRL::offset, variant == 3 ? 0 : st::TONEMAP_CTRL::GAMMA_ENABLE::mask);
            const std::uint32_t ctrl = variant == 0 ? 0 : variant == 3 ? st::CTRL::BILINEAR::mask
                                                                       : st::CTRL::BILINEAR::mask | st::CTRL::TONEMAP_ENABLE::mask;
            startBoth(rig, golden, ctrl);
            REQUIRE(golden.model.lastError().empty());
            compareFrame(rig, golden);
        }
    }
}

TEST_CASE("RTL stitcher: a frame of LUT jobs through the driver (the panorama, then a view), byte for byte as the model",
          "[rtl][stitcher][view]")
{
    // ip/stitcher-jobs.md: the driver programs LUT_*, OUT_* again before each START; the core
    // needs no change. A 48x24 rectilinear view after the 64x32 panorama, two frames (both
    // framebuffers of each job); the whole DDR and the registers compared after each.
    Ring8 ring(kBusy);
    ring.load(2);
    lut::GridParams params;
    params.type = lut::GridType::rectilinear;
    params.width = 48;
    params.height = 24;
    params.yaw = 0.3;
    params.pitch = 0.1;
    params.hfov = 1.0;
    auto grid = lut::PanoramaGrid::create(params);
    REQUIRE(grid);
    lut::BuildOptions options;
    options.k = 2;
    options.blend = lut::BlendMode::feather;
    auto built = lut::buildLut(ring.rig8, *grid, options);
    REQUIRE(built);
    auto bytes = lut::serializeLut(built->lut);
    REQUIRE(bytes);
    drivers::StitcherViewOutput rtlView, modelView;
    const std::uint32_t stride = drivers::StitcherDriver::framebufferStride(48);
    for (std::size_t i = 0; i < 2; ++i) {
        auto a = ring.rtlDma.allocate(stride * 24, "view fb"), b = ring.modelDma.allocate(stride * 24, "view fb");
        REQUIRE((a && b));
        REQUIRE((*a)->busAddress() == (*b)->busAddress());
        rtlView.framebuffers[i] = a->get();
        modelView.framebuffers[i] = b->get();
        ring.buffers.push_back(std::move(*a));
        ring.buffers.push_back(std::move(*b));
    }
    REQUIRE(ring.rtlDriver.addView(*bytes, 4, rtlView));
    REQUIRE(ring.modelDriver.addView(*bytes, 4, modelView));
    for (int frame = 0; frame < 2; ++frame) {
        INFO("frame " << frame);
        ring.driverFrame();
        REQUIRE(ring.rtlDriver.lastJobs().size() == 2);
        CHECK(ring.rtlDriver.viewLastFramebuffer(0) == unsigned(frame));
        CHECK(ring.rtlDriver.lastJobs()[1].perf.ddrWriteBytes == ring.modelDriver.lastJobs()[1].perf.ddrWriteBytes);
        const auto* fb = modelView.framebuffers[std::size_t(frame)];
        CHECK(std::count(fb->cpu(), fb->cpu() + stride * 24, std::uint8_t(0)) < std::ptrdiff_t(stride * 24 / 2));
    }
}

namespace {

// stitcher.sv's state_t in order (dbg_state[5:0]), for the throughput table's breakdown.
constexpr const char* kStateNames[64] = {
    "IDLE", "HDR", "HCHK", "HSIZE", "CRC", "CRCDONE", "CHECK", "RECIP", "PIX", "ENT", "DEC", "TEX", "W1", "TACC",
    "NORM1", "NORM2", "RAD", "SLOT", "VAL", "FLUSH", "WL_AW", "WL_RD", "WL_W", "LINE", "DRAIN", "FIN", "FAIL", "LW",
    "CW", "WL_RD2", "HA", "HB", "HDIV", "SRECIP", "RG", "RG2", "RGD", "RGQ", "RGA", "RGF", "?", "?", "?", "?", "?",
    "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?", "?"};

// What one driver frame of the throughput table measured.
struct Throughput {
    double cycles = 0;  // per output pixel (PERF_CYCLES)
    double hitRate = 0; // source cache
    double lut = 0, source = 0, write = 0; // DDR bytes per output pixel
    double sourceRatio = 0; // source bytes fetched / distinct source bytes touched
    double bytesPerCycle = 0; // read + written per cycle of the frame
};

// The driver's frame of a K-contribution ring8 LUT on `ring`, each 8-byte word the read port
// answers sorted into source (inside a camera frame) or LUT (the rest: header, CRC pass,
// entries), distinct source words counted once.
template <typename Ring> Throughput measure(Ring& ring, int k, const char* ddrName)
{
    ring.load(k);
    Rig& rig = ring.rig;
    std::uint64_t lutWords = 0, sourceWords = 0, distinct = 0;
    std::vector<bool> seen(ring.ddrSize / 8);
    rig.onRead = [&](std::uint64_t address) {
        for (const std::uint64_t base : ring.sources)
            if (address >= base && address < base + ring.frameBytes) {
                ++sourceWords;
                const std::size_t word = std::size_t(address - kDdrBase) / 8;
                if (!seen[word]) {
                    seen[word] = true;
                    ++distinct;
                }
                return;
            }
        ++lutWords;
    };
    const std::uint64_t rd0 = rig.reader.bytes(), wr0 = rig.writer.beats();
    rig.stateCycles = {};
    ring.driverFrame();
    rig.onRead = nullptr;
    Throughput t;
    const double pixels = double(Ring::W * Ring::H);
    const double cycles = rig.read(st::PERF_CYCLES::offset);
    const double hits = rig.top->dbg_cache_hits, misses = rig.top->dbg_cache_misses;
    const double read = double(rig.reader.bytes() - rd0), written = double(rig.writer.beats() - wr0) * 8;
    CHECK(read == double(lutWords + sourceWords) * 8);
    t.cycles = cycles / pixels;
    t.hitRate = hits / std::max(1.0, hits + misses);
    t.lut = double(lutWords) * 8 / pixels;
    t.source = double(sourceWords) * 8 / pixels;
    t.write = written / pixels;
    t.sourceRatio = double(sourceWords) / double(std::max<std::uint64_t>(1, distinct));
    t.bytesPerCycle = (read + written) / cycles;
    std::printf("| %-26s | %dx%d | %d | %6.1f | %.4f | %.3f | %5.1f | %6.1f | %4.1f | %5.3f | %5.2f |\n", ddrName,
                Ring::W, Ring::H, k, t.cycles, 1 / t.cycles, t.hitRate, t.lut, t.source, t.write, t.sourceRatio,
                t.bytesPerCycle);
    CHECK(cycles > pixels);
    CHECK(hits + misses > 0);
    // where the cycles went: the FSM states that took at least 1 % of the frame
    std::uint64_t busy = 0;
    for (std::size_t s = 1; s < rig.stateCycles.size(); ++s)
        busy += rig.stateCycles[s];
    std::string where;
    for (std::size_t s = 1; s < rig.stateCycles.size(); ++s)
        if (rig.stateCycles[s] * 100 >= busy) {
            char item[48];
            std::snprintf(item, sizeof item, " %s %.1f", kStateNames[s], double(rig.stateCycles[s]) / pixels);
            where += item;
        }
    std::printf("|   cycles/px by state:%s |\n", where.c_str());
    CHECK(double(busy) + 1 >= cycles); // the same edges, up to the one of the start
    return t;
}

hal::rtl::DdrTiming presetTiming(std::string_view name)
{
    const board::DdrPreset* preset = board::findDdrPreset(name);
    REQUIRE(preset);
    return hal::rtl::DdrTiming::fromPeak(preset->peakBytesPerSecond(), double(regs::panohead::capability::axi_clock_hz));
}

} // namespace

// The issue's throughput table: cycles per output pixel (PERF_CYCLES), pixels per clock,
// source-cache hit rate, DDR bytes per output pixel (LUT: header, CRC pass and entries;
// source; framebuffer writes), the source-traffic ratio (source bytes fetched over the
// distinct source bytes the frame touched: 1.0 is "each source byte read once") and the DDR
// bytes per cycle used, of the driver's frame on the ring8 LUTs at K = 1, 2, 4 with a
// zero-latency DDR and with each board's DDR preset through the DDR model (hal/rtl
// ddr_model.hpp: preset peak x 0.7 at the 100 MHz AXI clock, 20 cycles read latency, 8 bursts
// outstanding a port), and one 256x128 frame at K = 2 on the ZCU104 preset. Every frame byte
// for byte as the model. A DDR starved to 0.5 B/cycle shows the bandwidth limit binds.
TEST_CASE("RTL stitcher: throughput, cache hit rate and DDR bytes per output pixel", "[rtl][stitcher]")
{
    std::printf("| DDR | size | K | cycles/px | px/clk | hit rate | LUT B/px | source B/px | write B/px | source ratio | "
                "DDR B/cycle |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::map<std::string, std::map<int, Throughput>> rows;
    {
        Ring8 ring(Stalls{});
        for (int k : {1, 2, 4})
            rows["zero latency"][k] = measure(ring, k, "zero latency");
    }
    for (const board::DdrPreset& preset : board::ddrPresets()) {
        const std::string name(preset.name);
        Ring8 ring(Stalls{});
        const hal::rtl::DdrTiming timing = presetTiming(name);
        hal::rtl::DdrModel& ddr = ring.rig.attachDdr(timing);
        for (int k : {1, 2, 4}) {
            const std::uint64_t bytes0 = ddr.bytes(), cycles0 = ddr.cycles();
            rows[name][k] = measure(ring, k, preset.name.data());
            // what the model granted never exceeds the preset's usable peak, in any frame
            const double used = double(ddr.bytes() - bytes0) / double(ddr.cycles() - cycles0);
            CHECK(used <= timing.bytesPerCycle + (timing.bytesPerCycle + 8) / double(ddr.cycles() - cycles0));
            CHECK(used <= preset.peakBytesPerSecond() / double(regs::panohead::capability::axi_clock_hz));
            // a DDR with latency is never faster than none
            CHECK(rows[name][k].cycles >= rows["zero latency"][k].cycles);
            // the issue's source-traffic goal: what the prefetcher replaces early and fetches
            // again stays within 1.5x each source byte read once
            CHECK(rows[name][k].sourceRatio <= 1.5);
        }
    }
    for (int k : {1, 2, 4}) {
        INFO("K=" << k);
        // the slower memory never gives fewer cycles than the faster
        CHECK(rows["ddr3-1066-x32"][k].cycles >= rows["ddr4-2400-x64"][k].cycles);
        // more contributions, more cycles and more source traffic
        if (k > 1) {
            CHECK(rows["ddr4-2400-x64"][k].cycles > rows["ddr4-2400-x64"][k / 2].cycles);
            CHECK(rows["ddr4-2400-x64"][k].source > rows["ddr4-2400-x64"][k / 2].source);
        }
    }
    {
        // 0.5 B/cycle (50 MB/s at 100 MHz): the bucket binds, the frame takes at least its
        // bytes over the bandwidth, the pixels stay
        Ring8 ring(Stalls{});
        hal::rtl::DdrTiming starved = presetTiming("ddr4-2400-x64");
        starved.bytesPerCycle = 0.5;
        hal::rtl::DdrModel& ddr = ring.rig.attachDdr(starved);
        const Throughput t = measure(ring, 1, "starved: 0.5 B/cycle");
        CHECK(ddr.bytesPerCycleUsed() <= 0.5 + 1e-3);
        CHECK(t.cycles >= 0.99 * (t.lut + t.source + t.write) / 0.5);
        CHECK(t.cycles > rows["ddr4-2400-x64"][1].cycles * 1.5);
    }
    {
        // a larger panorama (rows closer together in the sources)
        Ring8Of<256, 128> ring(Stalls{});
        ring.rig.attachDdr(presetTiming("ddr4-2400-x64"));
        const Throughput t = measure(ring, 2, "ddr4-2400-x64");
        CHECK(t.sourceRatio <= 1.5);
    }
}

namespace {

// A valid scene every error case starts from: RGB888, 30 pixels wide (90-byte lines).
Scene baseScene(std::mt19937& random)
{
    for (;;) {
        Scene s = randomScene(random, kSmallDdr);
        if (s.width >= 30 && s.format == st::OUT_FORMAT::PIXEL::RGB888 && s.cameras < 8)
            return s;
    }
}

struct ErrorCase {
    const char* name;
    std::function<void(Scene&)> lut;                                // changes to the LUT file
    std::vector<std::pair<std::uint32_t, std::uint32_t>> registers; // after programming
    std::uint32_t ctrl;                                             // extra CTRL bits
    std::uint32_t code;                                             // the model's ERR_CODE
};

void rebuildCrc(Scene& s)
{
    const std::size_t header = hdr::HEADER_BYTES::read(s.lut);
    put16(s.lut, 28, crc32(std::span<const std::uint8_t>(s.lut).subspan(header)), 4);
}

} // namespace

TEST_CASE("RTL stitcher: every error the model reports, with its code, status and interrupt", "[rtl][stitcher]")
{
    std::mt19937 random(99);
    Rig rig(kSmallDdr, kBusy, 17);
    Golden golden(kSmallDdr);
    const Scene base = baseScene(random);
    using E = st::ERR_CODE::CODE;
    const std::uint32_t k = base.k, lutSize = std::uint32_t(base.lut.size());
    const std::vector<ErrorCase> cases = {
        {"bad magic", [](Scene& s) { s.lut[0] ^= 1; }, {}, 0, E::LUT_FORMAT},
        {"bad version", [](Scene& s) { s.lut[4] = 2; }, {}, 0, E::LUT_FORMAT},
        {"LUT_SIZE beyond the file", {}, {{st::LUT_SIZE::offset, lutSize + 8}}, 0, E::LUT_SIZE},
        {"LUT_SIZE below the fixed header", {}, {{st::LUT_SIZE::offset, 100}}, 0, E::DDR_READ},
        {"entry bytes not W x H x K x 8", [](Scene& s) { put16(s.lut, 24, hdr::ENTRY_BYTES::read(s.lut) - 8, 4); },
         {{st::LUT_SIZE::offset, lutSize - 8}}, 0, E::LUT_SIZE},
        {"header bytes below 128", [](Scene& s) { put16(s.lut, 6, 64, 2); }, {}, 0, E::LUT_SIZE},
        {"LUT_CRC_EXPECTED wrong", {}, {{st::LUT_CRC_EXPECTED::offset, 0x12345678}}, 0, E::LUT_CRC},
        {"an entry byte flipped", [](Scene& s) { s.lut[hdr::HEADER_BYTES::read(s.lut) + 5] ^= 0x10; }, {}, 0, E::LUT_CRC},
        {"LUT_K not the header's K", {}, {{st::LUT_K::offset, k % 4 + 1}}, 0, E::LUT_FORMAT},
        {"K above the design maximum",
         [](Scene& s) {
             std::vector<std::uint64_t> five(std::size_t(s.width) * s.height * 5, entry(0, 0, 63, 0, 0));
             s.lut = lutFile(s.width, s.height, 5, s.cameras, five);
         },
         {{st::LUT_K::offset, 5}}, 0, E::LUT_FORMAT},
        {"OUT_WIDTH not the LUT's", {}, {{st::OUT_WIDTH::offset, base.width + 1}}, 0, E::BAD_GEOMETRY},
        {"OUT_HEIGHT not the LUT's", {}, {{st::OUT_HEIGHT::offset, base.height + 1}}, 0, E::BAD_GEOMETRY},
        {"YUYV", {}, {{st::OUT_FORMAT::offset, st::OUT_FORMAT::PIXEL::YUYV}}, 0, E::BAD_GEOMETRY},
        {"format 5", {}, {{st::OUT_FORMAT::offset, 5}}, 0, E::BAD_GEOMETRY},
        {"stride not a multiple of 64", {}, {{st::OUT_STRIDE::offset, 100}}, 0, E::DDR_WRITE},
        {"stride shorter than a line", {}, {{st::OUT_STRIDE::offset, 64}}, 0, E::DDR_WRITE},
        {"framebuffer not 64-byte aligned", {}, {{st::OUT_ADDR::offset(0), std::uint32_t(base.outAddr[0] + 8)}}, 0, E::DDR_WRITE},
        {"tone-map operator 3", {}, {{st::TONEMAP_CTRL::offset, 3}}, st::CTRL::TONEMAP_ENABLE::mask, E::LUT_FORMAT},
        {"black level at full scale", {},
         {{st::SOURCE_LEVELS::offset, st::SOURCE_LEVELS::BLACK::make(1023) | st::SOURCE_LEVELS::BITS::make(10)}}, 0, E::BAD_GEOMETRY},
        {"source width 0", {}, {{st::CAM_SIZE::offset, st::CAM_SIZE::HEIGHT::make(base.camH)}}, 0, E::BAD_GEOMETRY},
        {"source stride shorter than a line", {}, {{st::CAM_STRIDE::offset, base.camW * 6 - 2}}, 0, E::BAD_GEOMETRY},
        {"HDR weight mode 3", {}, {{st::HDR_CTRL::offset, st::HDR_CTRL::WEIGHT::make(3)}}, st::CTRL::HDR_ENABLE::mask, E::LUT_FORMAT},
        {"multi-band with 0 levels (the core has no multi-band path at all)", {},
         {{st::MB_CTRL::offset, st::MB_CTRL::ENABLE::mask}}, 0, E::BAD_GEOMETRY},
        {"a camera beyond the LUT's camera count (pixels still written)",
         [](Scene& s) {
             const std::size_t header = hdr::HEADER_BYTES::read(s.lut);
             for (std::size_t i = 3; i < s.entries.size(); i += 7)
                 put16(s.lut, header + i * 8 + 4, s.cameras, 1);
             rebuildCrc(s);
         },
         {}, 0, E::CAM_INDEX},
        {"a camera beyond the 8 source ports",
         [](Scene& s) {
             s.lut[17] = 20; // camera_count 20, an entry names camera 12
             const std::size_t header = hdr::HEADER_BYTES::read(s.lut);
             put16(s.lut, header + 4, 12, 1);
             rebuildCrc(s);
         },
         {}, 0, E::CAM_INDEX},
        {"a good frame after the errors", {}, {}, 0, E::NONE},
    };
    for (const ErrorCase& c : cases) {
        INFO(c.name);
        Scene s = base;
        if (c.lut)
            c.lut(s);
        loadScene(rig, golden, s, random);
        programScene(rig, golden, s);
        for (const auto& [offset, value] : c.registers)
            both(rig, golden, offset, value);
        startBoth(rig, golden, s.ctrl | c.ctrl);
        CHECK(*golden.model.peek("ERR_CODE") == c.code);
        CHECK(rig.read(st::ERR_CODE::offset) == c.code);
        compareFrame(rig, golden);
    }
}

namespace {

// The case entries "N'dI: out = M'dV;" of a generated ROM file in the RTL directory.
std::map<unsigned, unsigned> romEntries(const std::string& file)
{
    std::ifstream in(std::string(CAMHEAD_SOURCE_DIR) + "/fpga-bitstreams/panohead/rtl/" + file);
    REQUIRE(in);
    std::stringstream text;
    text << in.rdbuf();
    const std::string body = text.str();
    std::map<unsigned, unsigned> entries;
    const std::regex item(R"((\d+)'d(\d+):\s*\w+\s*=\s*\d+'d(\d+);)");
    for (auto it = std::sregex_iterator(body.begin(), body.end(), item); it != std::sregex_iterator(); ++it) {
        const unsigned index = unsigned(std::stoul((*it)[2])), value = unsigned(std::stoul((*it)[3]));
        INFO(file << " entry " << index);
        CHECK(entries.emplace(index, value).second); // no index twice
    }
    return entries;
}

// Pixels of a LUT file whose slot 0 has the range bit.
std::size_t rangedPixels(std::span<const std::uint8_t> lut)
{
    const std::size_t header = hdr::HEADER_BYTES::read(lut), k = hdr::K::read(lut);
    std::size_t n = 0;
    for (std::size_t at = header; at + 8 * k <= lut.size(); at += 8 * k)
        n += lutfmt::entry::RANGE::get(lutfmt::loadLe<std::uint64_t>(lut.data() + at)) ? 1 : 0;
    return n;
}

} // namespace

// The ROMs hold the model's tables: computed here with the model's own expressions
// (stitcher_model.cpp's constructor), every index, the defaults (0) included.
TEST_CASE("RTL stitcher: the range, gamma and LOG mantissa ROMs hold the model's tables", "[rtl][stitcher]")
{
    const auto range = romEntries("stitcher_range_rom.sv");
    CHECK(range.size() == 146); // 0 from 146: the default
    for (unsigned i = 0; i < 256; ++i) {
        const double x = double(i) / 32.0;
        const auto expected = unsigned(std::lround(16384.0 * std::exp(-x * x / 2)));
        const auto found = range.find(i);
        INFO("range ROM entry " << i);
        CHECK((found == range.end() ? 0u : found->second) == expected);
    }
    CHECK(range.at(0) == 16384);
    const auto gamma = romEntries("stitcher_gamma_rom.sv");
    for (unsigned i = 0; i < 4096; ++i) {
        const double t = i / 4095.0;
        const double e = t <= 0.0031308 ? 12.92 * t : 1.055 * std::pow(t, 1 / 2.4) - 0.055;
        const auto found = gamma.find(i);
        INFO("gamma ROM entry " << i);
        CHECK((found == gamma.end() ? 0u : found->second) == unsigned(std::lround(e * 255.0)));
    }
    // LOG's mantissa ROM: log2(1 + i / 1024) u0.16, all 1025 entries; the core interpolates
    // with a 7-bit difference of consecutive entries
    const auto log2 = romEntries("stitcher_log2_rom.sv");
    CHECK(log2.size() == 1025);
    for (unsigned i = 0; i < 1025; ++i) {
        const auto found = log2.find(i);
        INFO("log2 ROM entry " << i);
        REQUIRE(found != log2.end());
        CHECK(found->second == unsigned(std::lround(std::log2(1.0 + double(i) / 1024.0) * 65536.0)));
        if (i > 0) {
            CHECK(found->second > log2.at(i - 1));
            CHECK(found->second - log2.at(i - 1) < 128);
        }
    }
    CHECK(log2.at(1024) == 65536);
}

// LOG in random scenes: TONEMAP_SCALE from 2^-16 to almost 2^16 (log-uniform) so that the
// radiances 2^16 + r reach every exponent of the log2 (r from 0 to the 2^40 cap: HDR with
// inverse exposures up to 2^32 - 1 in half of the large-scale rounds), white from 0 (taken
// as 1) and small values to 2^32 - 1, gamma on and off.
TEST_CASE("RTL stitcher: LOG tone map in random scenes, byte for byte as the model", "[rtl][stitcher]")
{
    std::mt19937 random(1848);
    Rig rig(kSmallDdr, kBusy, 17);
    Golden golden(kSmallDdr);
    loadResponse(rig, golden, random);
    int frames = 0;
    std::uint32_t minScale = ~0u, maxScale = 0, minWhite = ~0u, maxWhite = 0;
    for (int round = 0; round < 16; ++round) {
        Scene s = randomScene(random, kSmallDdr);
        const unsigned shift = unsigned(round * 32 / 15); // 0, 2, 4, .. 29, 32
        s.scale = shift == 0 ? 1 : (1u << (shift - 1)) + std::uint32_t(random() % (1u << (shift - 1)));
        // HDR radiances (up to 2^34) in half of the large-scale rounds reach the 2^40 cap
        if (round >= 8)
            s.ctrl = round % 2 ? s.ctrl | st::CTRL::HDR_ENABLE::mask : s.ctrl & ~st::CTRL::HDR_ENABLE::mask;
        for (unsigned c = 0; c < 8; ++c) // inverse exposures up to 2^32 - 1: E up to 2^34
            s.invExposure[c] = c % 2 ? 0xffffffffu : std::uint32_t(random()) >> (random() % 24);
        const unsigned w = unsigned(round % 5);
        s.white = w == 0 ? 0 : w == 1 ? 1 + unsigned(random() % 16) : w == 2 ? 0xffffffffu
                  : w == 3 ? unsigned(random() % 0x100000) : std::uint32_t(random());
        s.tonemapCtrl = st::TONEMAP_CTRL::GAMMA_ENABLE::make(round % 2) |
                        st::TONEMAP_CTRL::OPERATOR::make(st::TONEMAP_CTRL::OPERATOR::LOG);
        s.ctrl |= st::CTRL::TONEMAP_ENABLE::mask;
        minScale = std::min(minScale, s.scale);
        maxScale = std::max(maxScale, s.scale);
        minWhite = std::min(minWhite, s.white);
        maxWhite = std::max(maxWhite, s.white);
        INFO("round " << round << ": " << s.width << "x" << s.height << " K=" << s.k << " scale " << hex(s.scale, 8)
                      << " white " << hex(s.white, 8) << " ctrl " << hex(s.ctrl, 2));
        loadScene(rig, golden, s, random);
        programScene(rig, golden, s);
        startBoth(rig, golden, s.ctrl);
        REQUIRE(golden.model.lastError().empty());
        compareFrame(rig, golden);
        ++frames;
    }
    CHECK(golden.irqs == frames);
    CHECK(minScale == 1);
    CHECK(maxScale >= 0x80000000u);
    CHECK(minWhite == 0);
    CHECK(maxWhite == 0xffffffffu);
}

// Random scenes with the range term on: GAUSSIAN, no HDR, sigma_r from 1 (every index
// saturated at 255, d RECIP wrapping mod 2^64 on 16-bit codes) through 1/30 to almost 1,
// bit 38 on a random subset of pixels, every K x output format x bilinear/nearest.
TEST_CASE("RTL stitcher: adaptive Gaussian range term in random scenes, byte for byte as the model", "[rtl][stitcher]")
{
    const bool stalled = GENERATE(false, true);
    std::mt19937 random(stalled ? 2027 : 1931);
    Rig rig(kSmallDdr, stalled ? kBusy : Stalls{}, 13);
    Golden golden(kSmallDdr);
    const std::uint32_t formats[] = {st::OUT_FORMAT::PIXEL::RGB888, st::OUT_FORMAT::PIXEL::XRGB8888,
                                     st::OUT_FORMAT::PIXEL::MONO8};
    std::size_t ranged = 0, pixels = 0;
    int frames = 0;
    for (int round = 0; round < 24; ++round) {
        const unsigned k = unsigned(round % 4) + 1;
        const std::uint32_t format = formats[(round / 4) % 3];
        const bool bilinear = round / 12 == 0;
        Scene s;
        do
            s = randomScene(random, kSmallDdr);
        while (s.k != k || s.format != format);
        // bit 38 on every slot of a random subset of pixels (the builder's form) in most
        // rounds, on random slots (only slot 0's counts) in the others
        const bool perPixel = round % 3 != 0;
        for (std::size_t p = 0; p < s.entries.size() / k; ++p) {
            const bool on = random() % 3 != 0;
            for (std::size_t j = 0; j < k; ++j) {
                auto& e = s.entries[p * k + j];
                if (perPixel)
                    e = (e & ~(std::uint64_t(1) << 38)) | (std::uint64_t(on) << 38);
            }
        }
        const unsigned roll = unsigned(random() % 5);
        const unsigned sigmaR = roll == 0 ? 1 + unsigned(random() % 40) : roll == 1 ? 2185
                                : roll == 2 ? 65535 - unsigned(random() % 100)
                                            : 1 + unsigned(random() % 65535);
        s.lut = lutFile(s.width, s.height, s.k, s.cameras, s.entries, sigmaR);
        s.ctrl = (s.ctrl & ~(st::CTRL::BLEND::mask | st::CTRL::HDR_ENABLE::mask | st::CTRL::BILINEAR::mask)) |
                 st::CTRL::BLEND::make(st::CTRL::BLEND::GAUSSIAN) | st::CTRL::BILINEAR::make(bilinear ? 1 : 0);
        INFO("round " << round << ": " << s.width << "x" << s.height << " K=" << s.k << " sigma_r " << sigmaR
                      << " format " << s.format << " ctrl " << hex(s.ctrl, 2) << " levels " << hex(s.levels, 8));
        loadScene(rig, golden, s, random);
        programScene(rig, golden, s);
        startBoth(rig, golden, s.ctrl);
        REQUIRE(golden.model.lastError().empty());
        compareFrame(rig, golden);
        ranged += rangedPixels(s.lut);
        pixels += std::size_t(s.width) * s.height;
        ++frames;
    }
    CHECK(golden.irqs == frames);
    CHECK(ranged > pixels / 3);
    CHECK(ranged < pixels);
}

// The ring8 rig's LUTs built with the adaptive option (sigma_r 1/30, confidence 0.9)
// through the unchanged driver; the driver's own frame (its CTRL leaves BLEND at 0, so no
// range term) and frames with BLEND GAUSSIAN, bilinear and nearest, every output format.
TEST_CASE("RTL stitcher: ring8 LUTs with the adaptive option through the driver, K = 1..4", "[rtl][stitcher]")
{
    Ring8 ring(kBusy);
    Rig& rig = ring.rig;
    Golden& golden = ring.golden;
    for (int k = 1; k <= 4; ++k) {
        ring.load(k, true);
        REQUIRE(hdr::SIGMA_R::read(ring.lastLut) > 0);
        const std::size_t ranged = rangedPixels(ring.lastLut);
        CHECK(ranged > 0);
        CHECK(ranged < std::size_t(Ring8::W * Ring8::H));
        INFO("K=" << k << ", " << ranged << " range-weighted pixels");
        ring.driverFrame();
        const std::uint32_t gaussian = st::CTRL::BLEND::make(st::CTRL::BLEND::GAUSSIAN);
        for (std::uint32_t variant = 0; variant < 4; ++variant) {
            INFO("K=" << k << " variant " << variant);
            const std::uint32_t format = variant == 1 ? st::OUT_FORMAT::PIXEL::XRGB8888
                                         : variant == 2 ? st::OUT_FORMAT::PIXEL::MONO8
                                                        : st::OUT_FORMAT::PIXEL::RGB888;
            if (variant == 1)
                both(rig, golden, st::OUT_STRIDE::offset, (Ring8::W * 4 + 63) / 64 * 64);
            both(rig, golden, st::OUT_FORMAT::offset, format);
            both(rig, golden, st::TONEMAP_CTRL::offset, variant == 3 ? 0 : st::TONEMAP_CTRL::GAMMA_ENABLE::mask);
            const std::uint32_t ctrl = gaussian | (variant == 0 ? 0 : variant == 3 ? st::CTRL::BILINEAR::mask
                                                                   : st::CTRL::BILINEAR::mask | st::CTRL::TONEMAP_ENABLE::mask);
            startBoth(rig, golden, ctrl);
            REQUIRE(golden.model.lastError().empty());
            compareFrame(rig, golden);
        }
        // the driver's configuration (bilinear, CLIP, sRGB, RGB888) with and without the
        // range term on this LUT: what it costs in cycles
        both(rig, golden, st::OUT_STRIDE::offset, drivers::StitcherDriver::framebufferStride(Ring8::W));
        both(rig, golden, st::OUT_FORMAT::offset, st::OUT_FORMAT::PIXEL::RGB888);
        double cycles[2] = {};
        for (int on = 0; on < 2; ++on) {
            startBoth(rig, golden, (on ? gaussian : 0) | st::CTRL::BILINEAR::mask | st::CTRL::TONEMAP_ENABLE::mask);
            REQUIRE(golden.model.lastError().empty());
            compareFrame(rig, golden);
            cycles[on] = double(rig.read(st::PERF_CYCLES::offset)) / double(Ring8::W * Ring8::H);
        }
        std::printf("stitcher RTL %dx%d K=%d latency + stalls, %zu range-weighted pixels: %.1f cycles/pixel "
                    "with the range term, %.1f without\n",
                    Ring8::W, Ring8::H, k, ranged, cycles[1], cycles[0]);
    }
}

TEST_CASE("RTL stitcher: what the core does not implement stops with BAD_GEOMETRY and writes nothing", "[rtl][stitcher]")
{
    std::mt19937 random(123);
    Rig rig(kSmallDdr, {}, 5);
    Golden golden(kSmallDdr); // holds the DDR as it was before the frame
    Scene s = baseScene(random);
    s.ctrl &= ~st::CTRL::HDR_ENABLE::mask;
    // OUT_WIDTH one above the line buffer (MAX_OUT_WIDTH 4096), one line, K = 1
    s.width = 4097;
    s.height = 1;
    s.k = 1;
    s.entries.assign(s.width, entry(0, 0, 0, 16384, 256));
    s.outStride = (s.width * 3 + 63) / 64 * 64;
    s.outAddr[1] = s.outAddr[0] + s.outStride;
    REQUIRE(s.outAddr[1] + s.outStride < kDdrBase + kSmallDdr);
    s.lut = lutFile(s.width, s.height, s.k, s.cameras, s.entries);
    loadScene(rig, golden, s, random);
    programScene(rig, golden, s);
    rig.write(st::IRQ_STATUS::offset, 0xffffffffu);
    rig.write(st::CTRL::offset, s.ctrl | st::CTRL::START::mask);
    REQUIRE(rig.irq.wait(hal::Nanos(0)));
    CHECK(rig.read(st::ERR_CODE::offset) == st::ERR_CODE::CODE::BAD_GEOMETRY);
    CHECK(rig.read(st::STATUS::offset) == (st::STATUS::ERROR::mask | st::STATUS::LUT_VALID::mask));
    CHECK(rig.read(st::IRQ_STATUS::offset) == st::IRQ_STATUS::ERROR::mask);
    CHECK(firstDifference(rig, golden) == rig.ddr.size());
    // the model does run it (it is the reference for when the core does)
    startBoth(rig, golden, s.ctrl);
    CHECK(golden.model.lastError().empty());
}
