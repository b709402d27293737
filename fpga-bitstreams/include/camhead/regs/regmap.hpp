// Register maps and design manifests as data: the runtime view of what
// tools/regmap/regmap_gen.py generates from fpga-bitstreams/<design>/*.json.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace camhead::regs {

// rw: read/write; ro: read only (writes refused); wo: write only (reads 0);
// rc: read clears; w1c: write one to clear a bit.
enum class Access : std::uint8_t { rw, ro, wo, rc, w1c };

std::string_view accessName(Access access);
std::optional<Access> parseAccess(std::string_view name);

struct EnumValue {
    std::string_view name;
    std::uint32_t value;
    std::string_view description;
};

struct Field {
    std::string_view name;
    std::uint8_t lsb;
    std::uint8_t width;
    std::string_view description;
    std::span<const EnumValue> enums;
    // The field's own class; the register's unless the source says otherwise
    // (a self-clearing strobe is wo in an rw register, a status bit ro).
    Access access;

    constexpr std::uint32_t mask() const
    {
        return (width >= 32 ? 0xffffffffu : ((1u << width) - 1u)) << lsb;
    }
    constexpr std::uint32_t extract(std::uint32_t reg) const { return (reg & mask()) >> lsb; }
    constexpr std::uint32_t insert(std::uint32_t reg, std::uint32_t value) const
    {
        return (reg & ~mask()) | ((value << lsb) & mask());
    }
    const EnumValue* findEnum(std::uint32_t value) const;
    const EnumValue* findEnum(std::string_view name) const;
};

struct Register {
    std::string_view name; // array elements are expanded: HIST0 .. HIST63
    std::uint32_t offset;
    Access access;
    std::uint32_t reset;
    std::string_view description;
    std::span<const Field> fields;
    // Why software may not write it while the head streams (from the map's
    // "guarded" key); empty when it is free to write.
    std::string_view guarded = {};

    const Field* findField(std::string_view name) const;
};

struct IpCore {
    std::string_view name; // "sysid", "camrx", ...
    std::string_view description;
    std::uint32_t windowSize; // bytes
    std::span<const Register> registers;

    const Register* findRegister(std::string_view name) const;
    const Register* findRegister(std::uint32_t offset) const;
};

struct Instance {
    std::string_view name; // "camrx0"
    const IpCore* ip;
    std::uint64_t base; // physical address in the PL address map
    std::uint32_t size;
    int irq; // GIC SPI number, -1 when none
};

struct Capability {
    std::string_view name;
    std::uint32_t value;
};

struct Design {
    std::string_view name; // "panohead"
    std::uint32_t id;      // value of sysid.DESIGN_ID
    std::uint32_t version; // value of sysid.VERSION: major<<16 | minor<<8 | patch
    std::string_view description;
    std::span<const IpCore* const> ipCores;
    std::span<const Instance> instances;
    std::span<const Capability> capabilities;

    const Instance* findInstance(std::string_view name) const;
    const IpCore* findIpCore(std::string_view name) const;
    std::optional<std::uint32_t> capability(std::string_view name) const;
};

// Every design compiled into this build.
std::span<const Design* const> designs();
const Design* findDesign(std::string_view name);
const Design* findDesignById(std::uint32_t id);

} // namespace camhead::regs
