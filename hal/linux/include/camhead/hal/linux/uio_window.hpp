// The register window of a UIO device's memory map.
#pragma once

#include "camhead/hal/linux/mapped_window.hpp"

#include <cstdint>
#include <string>

namespace camhead::hal::linux {

// Made by UioDevice::mapWindow(); a distinct type so logs and tools can tell
// a UIO-backed window from a /dev/mem one.
class UioWindow final : public MappedWindow {
public:
    UioWindow(std::string name, MappedRegion region, std::uint64_t physBase);
};

} // namespace camhead::hal::linux
