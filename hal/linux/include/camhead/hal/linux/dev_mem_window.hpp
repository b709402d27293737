// An MMIO window onto physical memory through /dev/mem.
#pragma once

#include "camhead/hal/linux/mapped_window.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace camhead::hal::linux {

// For bring-up and IP without a UIO node; needs root and a kernel without
// CONFIG_STRICT_DEVMEM restrictions on the range.
class DevMemWindow final : public MappedWindow {
public:
    // Map `size` bytes at physical address `physAddress` (4-byte aligned, any
    // page offset). `devMemPath` is parameterizable so tests can map a file.
    // Errors: unaligned, invalid_argument (zero size), not_found, io.
    static Result<std::unique_ptr<DevMemWindow>> open(std::string name, std::uint64_t physAddress,
                                                      std::uint64_t size,
                                                      const std::string& devMemPath = "/dev/mem");

private:
    DevMemWindow(std::string name, MappedRegion region, std::uint64_t physBase)
        : MappedWindow(std::move(name), std::move(region), physBase)
    {
    }
};

} // namespace camhead::hal::linux
