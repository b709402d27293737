// Stitcher golden model error paths, with tiny hand-built LUTs
// (fpga-bitstreams/panohead/lut-format.md).
#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;
namespace st = camhead::regs::panohead::stitcher;

namespace {

constexpr std::uint64_t ddrBase = 0x1000'0000;
constexpr std::uint64_t lutAddr = ddrBase;
constexpr std::uint64_t camAddr = ddrBase + 0x1'0000;
constexpr std::uint64_t outAddr = ddrBase + 0x2'0000;

void put(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint64_t value, int size)
{
    for (int i = 0; i < size; ++i)
        bytes[at + std::size_t(i)] = static_cast<std::uint8_t>(value >> (8 * i));
}

// A 2x1 panorama, K = 1, one 4x4 camera: pixel 0 takes camera `camera`
// at source (1, 1) with full weight and unity gain, pixel 1 is empty.
std::vector<std::uint8_t> tinyLut(unsigned camera)
{
    const std::size_t header = 192; // roundup(128 + 32 x 1, 64)
    std::vector<std::uint8_t> lut(header + 2 * 8, 0);
    put(lut, 0, 0x54554c43, 4); // "CLUT"
    put(lut, 4, 1, 2);
    put(lut, 6, header, 2);
    put(lut, 8, 2, 4);  // W
    put(lut, 12, 1, 4); // H
    lut[16] = 1;        // K
    lut[17] = 1;        // cameras
    lut[18] = 0;        // nearest
    lut[20] = 8;
    lut[21] = 4;
    lut[22] = 14;
    lut[23] = 8;
    put(lut, 24, 16, 4); // entry bytes
    const std::uint64_t entry = std::uint64_t(1 << 4) | std::uint64_t(1 << 4) << 16 |
                                std::uint64_t(camera) << 32 | std::uint64_t(16384) << 39 |
                                std::uint64_t(256) << 54;
    put(lut, header, entry, 8);
    put(lut, header + 8, 0x0000003F00000000ull, 8);
    const std::uint32_t crc = crc32(std::span<const std::uint8_t>(lut).subspan(header));
    put(lut, 28, crc, 4);
    return lut;
}

struct Rig {
    EmuMemory memory{ddrBase, 1 << 20};
    int irqs = 0;
    StitcherModel model{"stitcher", *regs::findDesign("panohead")->findIpCore("stitcher"), memory,
                        4, [this] {
                            ++irqs;
                        }};

    // Loads `lut`, expects `crc`, and programs a complete frame around it.
    void program(const std::vector<std::uint8_t>& lut, std::uint32_t crc)
    {
        auto at = memory.map(lutAddr, lut.size());
        REQUIRE(at);
        std::copy(lut.begin(), lut.end(), at->begin());
        auto cam = memory.map(camAddr, 64 * 4);
        REQUIRE(cam);
        std::fill(cam->begin(), cam->end(), std::uint8_t{0});
        REQUIRE(model.mmioWrite(st::LUT_ADDR_LO::offset, std::uint32_t(lutAddr)));
        REQUIRE(model.mmioWrite(st::LUT_SIZE::offset, std::uint32_t(lut.size())));
        REQUIRE(model.mmioWrite(st::LUT_CRC_EXPECTED::offset, crc));
        REQUIRE(model.mmioWrite(st::LUT_K::offset, 1));
        REQUIRE(model.mmioWrite(st::CAM_BASE::offset(0), std::uint32_t(camAddr)));
        REQUIRE(model.mmioWrite(st::CAM_STRIDE::offset, 64));
        REQUIRE(model.mmioWrite(st::CAM_SIZE::offset,
                                st::CAM_SIZE::WIDTH::make(4) | st::CAM_SIZE::HEIGHT::make(4)));
        REQUIRE(model.mmioWrite(st::OUT_WIDTH::offset, 2));
        REQUIRE(model.mmioWrite(st::OUT_HEIGHT::offset, 1));
        REQUIRE(model.mmioWrite(st::OUT_ADDR::offset(0), std::uint32_t(outAddr)));
        REQUIRE(model.mmioWrite(st::OUT_STRIDE::offset, 64));
        REQUIRE(model.mmioWrite(st::IRQ_ENABLE::offset,
                                st::IRQ_ENABLE::DONE::make(1) | st::IRQ_ENABLE::ERROR::make(1)));
    }
    std::uint32_t start(std::uint32_t extraCtrl = 0)
    {
        REQUIRE(model.mmioWrite(st::CTRL::offset, st::CTRL::START::make(1) | extraCtrl));
        return *model.peek("ERR_CODE");
    }
};

std::uint32_t lutCrc(const std::vector<std::uint8_t>& lut)
{
    return crc32(std::span<const std::uint8_t>(lut).subspan(192));
}

} // namespace

TEST_CASE("a well-formed tiny LUT stitches a frame", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut));
    CHECK(rig.start() == st::ERR_CODE::CODE::NONE);
    CHECK(rig.model.lastError().empty());
    CHECK(st::STATUS::DONE::get(*rig.model.peek("STATUS")) == 1);
    CHECK(*rig.model.peek("PERF_FRAMES") == 1);
    CHECK(rig.irqs == 1);
}

TEST_CASE("a LUT whose CRC differs from LUT_CRC_EXPECTED stops with LUT_CRC", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut) ^ 1u);
    CHECK(rig.start() == st::ERR_CODE::CODE::LUT_CRC);
    const std::uint32_t status = *rig.model.peek("STATUS");
    CHECK(st::STATUS::ERROR::get(status) == 1);
    CHECK(st::STATUS::LUT_VALID::get(status) == 0);
    CHECK(*rig.model.peek("LUT_CRC_COMPUTED") == lutCrc(lut));
    CHECK(rig.model.lastError() ==
          "stitcher: LUT CRC " + hex(lutCrc(lut), 8) + " != expected " + hex(lutCrc(lut) ^ 1u, 8));
    CHECK(st::IRQ_STATUS::ERROR::get(*rig.model.peek("IRQ_STATUS")) == 1);
    CHECK(rig.irqs == 1);
}

TEST_CASE("a LUT entry naming a camera beyond the table stops with CAM_INDEX", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(5);
    rig.program(lut, lutCrc(lut));
    CHECK(rig.start() == st::ERR_CODE::CODE::CAM_INDEX);
    CHECK(rig.model.lastError() ==
          "stitcher: a LUT entry names a camera without a source frame (index >= 1)");
    CHECK(st::STATUS::DONE::get(*rig.model.peek("STATUS")) == 0);
}

TEST_CASE("HDR_ENABLE merges radiance scaled by HDR_INV_EXPOSURE and counts clipped pixels",
          "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut));
    REQUIRE(rig.model.mmioWrite(st::OUT_INDEX::offset, 0)); // every frame into OUT_ADDR0
    auto texel = [&](std::uint16_t code) {
        auto cam = rig.memory.map(camAddr + 64 + 6, 6);
        REQUIRE(cam);
        for (int ch = 0; ch < 3; ++ch) {
            (*cam)[std::size_t(2 * ch)] = std::uint8_t(code & 0xff);
            (*cam)[std::size_t(2 * ch + 1)] = std::uint8_t(code >> 8);
        }
    };
    auto out = [&] { return int((*rig.memory.map(outAddr, 3))[0]); };
    texel(543); // (543 - 64) / 959 = 0.4995 of full scale
    REQUIRE(rig.model.mmioWrite(st::HDR_INV_EXPOSURE::offset(0), 0x18000)); // 1.5
    REQUIRE(rig.model.mmioWrite(st::HDR_CTRL::offset, st::HDR_CTRL::WEIGHT::make(st::HDR_CTRL::WEIGHT::HAT)));
    CHECK(rig.start() == st::ERR_CODE::CODE::NONE);
    CHECK(out() == 127); // LDR path: 255 * 0.4995
    CHECK(rig.start(st::CTRL::HDR_ENABLE::make(1)) == st::ERR_CODE::CODE::NONE);
    CHECK(rig.model.lastError().empty());
    CHECK(out() == 191); // 255 * 0.7492
    CHECK(*rig.model.peek("HDR_STAT_COVERED") == 1);
    CHECK(*rig.model.peek("HDR_STAT_CLIP_HIGH") == 0);
    CHECK(*rig.model.peek("HDR_STAT_RAD_MAX") / 65536.0 == Approx(1.5 * 479 / 959).epsilon(1e-4));
    CHECK(*rig.model.peek("HDR_STAT_RAD_MIN") / 16777216.0 == Approx(1.5 * 479 / 959).epsilon(1e-6));
    // A saturated sample has hat weight 0: the pixel falls back to the LUT weights and counts as clipped.
    texel(1023);
    CHECK(rig.start(st::CTRL::HDR_ENABLE::make(1)) == st::ERR_CODE::CODE::NONE);
    CHECK(out() == 255);
    CHECK(*rig.model.peek("HDR_STAT_CLIP_HIGH") == 1);
    CHECK(*rig.model.peek("HDR_STAT_RAD_MAX") == 0);
    // An inverse response table replaces the linear path.
    REQUIRE(rig.model.mmioWrite(st::RESPONSE_INDEX::offset, 543));
    REQUIRE(rig.model.mmioWrite(st::RESPONSE_DATA::offset, 1u << 23)); // f^-1(543) = 0.5
    CHECK(*rig.model.peek("RESPONSE_INDEX") == 544);
    texel(543);
    REQUIRE(rig.model.mmioWrite(st::HDR_CTRL::offset, st::HDR_CTRL::RESPONSE_ENABLE::make(1)));
    CHECK(rig.start(st::CTRL::HDR_ENABLE::make(1)) == st::ERR_CODE::CODE::NONE);
    CHECK(out() == 191); // 255 * 0.5 * 1.5 = 191.25
    CHECK(*rig.model.peek("HDR_STAT_RAD_MIN") == 3u << 22); // 0.75 in u8.24
}

TEST_CASE("tone-mapping operators in fixed point", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut));
    REQUIRE(rig.model.mmioWrite(st::OUT_INDEX::offset, 0)); // every frame into OUT_ADDR0
    auto cam = rig.memory.map(camAddr + 64 + 6, 6);
    REQUIRE(cam);
    for (int ch = 0; ch < 3; ++ch) {
        (*cam)[std::size_t(2 * ch)] = 0xff; // 1023: radiance 1.0
        (*cam)[std::size_t(2 * ch + 1)] = 0x03;
    }
    auto code = [&](std::uint32_t op, double scale) {
        REQUIRE(rig.model.mmioWrite(st::TONEMAP_CTRL::offset, st::TONEMAP_CTRL::OPERATOR::make(op)));
        REQUIRE(rig.model.mmioWrite(st::TONEMAP_SCALE::offset, std::uint32_t(scale * 65536)));
        REQUIRE(rig.model.mmioWrite(st::TONEMAP_WHITE::offset, 4u << 16));
        REQUIRE(rig.start(st::CTRL::TONEMAP_ENABLE::make(1)) == st::ERR_CODE::CODE::NONE);
        return int((*rig.memory.map(outAddr, 1))[0]);
    };
    // x = 2, W = 4: Reinhard 2 (1 + 2/16) / 3 = 0.75; log2(3) / log2(5) = 0.6826; clip 0.5.
    CHECK(code(st::TONEMAP_CTRL::OPERATOR::CLIP, 2) == 128);
    CHECK(std::abs(code(st::TONEMAP_CTRL::OPERATOR::REINHARD, 2) - 191) <= 1);
    CHECK(std::abs(code(st::TONEMAP_CTRL::OPERATOR::LOG, 2) - 174) <= 1);
    // At the white point both curves reach 1.
    CHECK(code(st::TONEMAP_CTRL::OPERATOR::REINHARD, 4) >= 254);
    CHECK(code(st::TONEMAP_CTRL::OPERATOR::LOG, 4) >= 254);
}

TEST_CASE("a LUT_K that disagrees with the LUT header stops with LUT_FORMAT", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut));
    REQUIRE(rig.model.mmioWrite(st::LUT_K::offset, 2));
    CHECK(rig.start() == st::ERR_CODE::CODE::LUT_FORMAT);
}

TEST_CASE("the stitcher resets LUT_K to the design's maximum contributions", "[emu][stitcher]")
{
    Rig rig;
    CHECK(st::LUT_K::K::get(*rig.model.mmioRead(st::LUT_K::offset)) == 4);
    CHECK(*rig.model.mmioRead(st::TONEMAP_SCALE::offset) == 0x00010000);
    CHECK(st::SOURCE_LEVELS::BLACK::get(*rig.model.mmioRead(st::SOURCE_LEVELS::offset)) == 64);
}

TEST_CASE("multi-band blending: LEVELS 1..6 only, and not with the HDR merge", "[emu][stitcher]")
{
    Rig rig;
    const auto lut = tinyLut(0);
    rig.program(lut, lutCrc(lut));
    CHECK(st::MB_CTRL::LEVELS::get(*rig.model.peek("MB_CTRL")) == 4); // the reset value
    for (std::uint32_t levels : {0u, 7u}) {
        REQUIRE(rig.model.mmioWrite(st::MB_CTRL::offset, st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(levels)));
        CHECK(rig.start() == st::ERR_CODE::CODE::BAD_GEOMETRY);
        CHECK(rig.model.lastError() == "stitcher: MB_CTRL.LEVELS " + std::to_string(levels) + " is not 1..6");
    }
    REQUIRE(rig.model.mmioWrite(st::MB_CTRL::offset, st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(2)));
    CHECK(rig.start(st::CTRL::HDR_ENABLE::make(1)) == st::ERR_CODE::CODE::BAD_GEOMETRY);
    CHECK(rig.model.lastError() == "stitcher: multi-band blending with the HDR merge is not modelled");
    CHECK(rig.start() == st::ERR_CODE::CODE::NONE);
}
