// The performance counter block the panohead cores share (stitcher, flow):
// cycles busy, DDR bytes read and written, frames done.
#pragma once

#include "camhead/hal/mmio.hpp"

#include <cstdint>

namespace camhead::drivers {

struct IpPerf {
    std::uint32_t cycles = 0;
    std::uint32_t ddrReadBytes = 0;
    std::uint32_t ddrWriteBytes = 0;
    std::uint32_t frames = 0;
};

// The block's registers at the offsets the core's map gives them.
struct PerfOffsets {
    std::uint32_t cycles, ddrReadBytes, ddrWriteBytes, frames;
};

Result<IpPerf> readPerfCounters(hal::MmioWindow& window, const PerfOffsets& offsets);

} // namespace camhead::drivers
