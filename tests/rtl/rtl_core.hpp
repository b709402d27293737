// One verilated PL core behind its AXI4-Lite window: what every tests/rtl rig starts from.
#pragma once

#include "verilated.h"

#include "camhead/hal/rtl/axi_lite_window.hpp"
#include "camhead/regs/panohead_manifest.hpp"

#include <catch2/catch.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace camhead::rtltest {

template <typename Top> struct RtlCore {
    std::unique_ptr<VerilatedContext> context = std::make_unique<VerilatedContext>();
    std::unique_ptr<Top> top = std::make_unique<Top>(context.get());
    hal::rtl::AxiLiteWindow<Top> window;

    // The window of a manifest instance (its name, size and bus address).
    explicit RtlCore(const regs::InstanceDef& instance)
        : window(std::string(instance.name), *top, instance.size, instance.base)
    {
    }

    std::uint32_t read(std::uint32_t offset)
    {
        auto value = window.read32(offset);
        REQUIRE(value);
        return *value;
    }
    void write(std::uint32_t offset, std::uint32_t value) { REQUIRE(window.write32(offset, value)); }
};

} // namespace camhead::rtltest
