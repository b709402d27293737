// Compile-time building blocks of the generated typed register headers.
//
// tools/regmap/regmap_gen.py emits, per IP core, a namespace holding one
// struct per register whose nested structs are its fields, each derived from
// BitField, so driver code reads like
//
//     namespace camrx = camhead::regs::panohead::camrx;
//     std::uint32_t ctrl = camrx::CTRL::ENABLE::set(camrx::CTRL::reset, 1);
//     auto pattern = camrx::CTRL::TEST_PATTERN::get(value);
//
// Nothing here touches hardware: these are pure functions on 32-bit values.
#pragma once

#include "camhead/regs/regmap.hpp"

#include <cstdint>
#include <string_view>

namespace camhead::regs {

// The low `width` bits set; width 32 gives all ones.
constexpr std::uint32_t lowBits(unsigned width)
{
    return width >= 32 ? 0xffffffffu : (1u << width) - 1u;
}

// A field of bits [Lsb, Lsb + Width) of a 32-bit register.
template <std::uint8_t Lsb, std::uint8_t Width, Access FieldAccess>
struct BitField {
    static_assert(Width >= 1 && Width <= 32 && Lsb + Width <= 32, "field outside 32 bits");

    static constexpr std::uint8_t lsb = Lsb;
    static constexpr std::uint8_t width = Width;
    static constexpr std::uint8_t shift = Lsb;
    static constexpr std::uint32_t maxValue = lowBits(Width);
    static constexpr std::uint32_t mask = maxValue << Lsb;
    static constexpr Access access = FieldAccess;

    // The field's value in register value `reg`.
    static constexpr std::uint32_t get(std::uint32_t reg) { return (reg & mask) >> shift; }
    // True when any bit of the field is set in `reg`.
    static constexpr bool isSet(std::uint32_t reg) { return (reg & mask) != 0; }
    // `reg` with the field replaced by `value` (bits above the width dropped).
    static constexpr std::uint32_t set(std::uint32_t reg, std::uint32_t value)
    {
        return (reg & ~mask) | make(value);
    }
    // `value` in the field's position, every other bit zero; combine with |.
    static constexpr std::uint32_t make(std::uint32_t value) { return (value << shift) & mask; }
    // True when `value` fits the field without truncation.
    static constexpr bool fits(std::uint32_t value) { return value <= maxValue; }
};

// One IP instance of a design's address map, as the manifest header gives it.
struct InstanceDef {
    std::string_view name; // "camrx0"
    std::string_view ip;   // "camrx"
    std::uint64_t base;    // physical address in the PL address map
    std::uint32_t size;    // window size in bytes
    int irq;               // GIC SPI number, -1 when none
};

} // namespace camhead::regs
