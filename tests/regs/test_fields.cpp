// Field insert and extract, typed (BitField) and from the runtime table.
#include "camhead/regs/panohead.hpp"
#include "camhead/regs/regmap.hpp"
#include "camhead/regs/typed.hpp"

#include <catch2/catch.hpp>

using namespace camhead;

namespace camrx = regs::panohead::camrx;

TEST_CASE("a typed field extracts its bits and ignores the others", "[regs][fields]")
{
    using Pattern = camrx::CTRL::TEST_PATTERN; // bits 6:4
    CHECK(Pattern::mask == 0x70u);
    CHECK(Pattern::maxValue == 7u);
    CHECK(Pattern::get(0x0000'0050u) == 5u);
    CHECK(Pattern::get(0xffff'ff8fu) == 0u);
    CHECK(Pattern::get(0xffff'ffffu) == 7u);
}

TEST_CASE("a typed field set replaces only its bits and truncates a value too wide", "[regs][fields]")
{
    using Pattern = camrx::CTRL::TEST_PATTERN;
    CHECK(Pattern::set(0xffff'ffffu, Pattern::OFF) == 0xffff'ff8fu);
    CHECK(Pattern::set(0u, Pattern::CHECKER) == 0x40u);
    CHECK(Pattern::set(0u, 0xfu) == 0x70u);
    CHECK_FALSE(Pattern::fits(8u));
    CHECK(Pattern::fits(7u));
}

TEST_CASE("typed fields compose a register value with make and read back with get", "[regs][fields]")
{
    const std::uint32_t ctrl = camrx::CTRL::ENABLE::make(1) | camrx::CTRL::TEST_PATTERN::make(camrx::CTRL::TEST_PATTERN::RAMP_V) |
                               camrx::CTRL::STATS_ENABLE::make(1);
    CHECK(ctrl == 0x131u);
    CHECK(camrx::CTRL::ENABLE::isSet(ctrl));
    CHECK_FALSE(camrx::CTRL::SOFT_RESET::isSet(ctrl));
    CHECK(camrx::CTRL::TEST_PATTERN::get(ctrl) == camrx::CTRL::TEST_PATTERN::RAMP_V);
}

TEST_CASE("full-width and top-bit fields have correct masks", "[regs][fields]")
{
    CHECK(regs::lowBits(32) == 0xffff'ffffu);
    CHECK(regs::lowBits(1) == 1u);
    using Whole = regs::BitField<0, 32, regs::Access::rw>;
    CHECK(Whole::mask == 0xffff'ffffu);
    CHECK(Whole::set(0x1234u, 0xdead'beefu) == 0xdead'beefu);
    CHECK(camrx::RING_INDEX::VALID::mask == 0x8000'0000u);
    CHECK(camrx::RING_INDEX::VALID::get(0x8000'0002u) == 1u);
    CHECK(camrx::GEOMETRY::HEIGHT::get(camrx::GEOMETRY::WIDTH::make(1280) | camrx::GEOMETRY::HEIGHT::make(960)) == 960u);
}

TEST_CASE("typed fields are usable in constant expressions", "[regs][fields]")
{
    constexpr std::uint32_t value = camrx::PIXEL_FORMAT::FORMAT::make(camrx::PIXEL_FORMAT::FORMAT::RAW12) |
                                    camrx::PIXEL_FORMAT::BAYER_ORDER::make(camrx::PIXEL_FORMAT::BAYER_ORDER::BGGR);
    static_assert(camrx::PIXEL_FORMAT::BAYER_ORDER::get(value) == camrx::PIXEL_FORMAT::BAYER_ORDER::BGGR);
    CHECK(value == 0x32u);
}

TEST_CASE("the runtime field and the typed field agree on mask, insert and extract", "[regs][fields]")
{
    const regs::Field* field = regs::findDesign("panohead")->findIpCore("camrx")->findRegister("CTRL")->findField("TEST_PATTERN");
    REQUIRE(field != nullptr);
    CHECK(field->mask() == camrx::CTRL::TEST_PATTERN::mask);
    for (std::uint32_t reg : {0u, 0xffff'ffffu, 0x1234'5678u})
        for (std::uint32_t v = 0; v <= 7; ++v) {
            CHECK(field->insert(reg, v) == camrx::CTRL::TEST_PATTERN::set(reg, v));
            CHECK(field->extract(reg) == camrx::CTRL::TEST_PATTERN::get(reg));
        }
}

TEST_CASE("every field of every design round-trips its largest value and leaves other bits alone", "[regs][fields]")
{
    for (const regs::Design* design : regs::designs())
        for (const regs::IpCore* ip : design->ipCores)
            for (const regs::Register& reg : ip->registers)
                for (const regs::Field& field : reg.fields) {
                    INFO(design->name << "." << ip->name << "." << reg.name << "." << field.name);
                    const std::uint32_t top = field.mask() >> field.lsb;
                    REQUIRE(field.mask() != 0);
                    CHECK(field.extract(field.insert(0u, top)) == top);
                    CHECK(field.insert(0u, top) == field.mask());
                    CHECK(field.insert(0xffff'ffffu, 0u) == ~field.mask());
                    CHECK(field.extract(field.insert(0xa5a5'a5a5u, 1u)) == 1u);
                    CHECK((field.insert(0xa5a5'a5a5u, 1u) & ~field.mask()) == (0xa5a5'a5a5u & ~field.mask()));
                }
}

TEST_CASE("the fields of a register never overlap and fit in 32 bits", "[regs][fields]")
{
    for (const regs::Design* design : regs::designs())
        for (const regs::IpCore* ip : design->ipCores)
            for (const regs::Register& reg : ip->registers) {
                INFO(ip->name << "." << reg.name);
                std::uint32_t used = 0;
                for (const regs::Field& field : reg.fields) {
                    CHECK(field.lsb + field.width <= 32);
                    CHECK((used & field.mask()) == 0u);
                    used |= field.mask();
                }
                if (!reg.fields.empty())
                    CHECK((reg.reset & ~used) == 0u);
            }
}

TEST_CASE("the writable mask covers the rw, wo and w1c fields only", "[regs][fields]")
{
    CHECK(camrx::CTRL::writableMask == (camrx::CTRL::ENABLE::mask | camrx::CTRL::SOFT_RESET::mask |
                                        camrx::CTRL::TEST_PATTERN::mask | camrx::CTRL::STATS_ENABLE::mask));
    CHECK(camrx::STATUS::writableMask == 0u);
    CHECK(camrx::ERR_FLAGS::writableMask == 0xfu);
    CHECK(camrx::RING_STRIDE::writableMask == 0xffff'ffffu);
    CHECK(camrx::FRAME_COUNT::writableMask == 0u);
    CHECK(camrx::CTRL::usedMask == 0x173u);
    CHECK(camrx::RING_STRIDE::usedMask == 0xffff'ffffu);
}
