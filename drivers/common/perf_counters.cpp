// Reading a core's performance counter block.
#include "camhead/drivers/perf_counters.hpp"

namespace camhead::drivers {

Result<IpPerf> readPerfCounters(hal::MmioWindow& window, const PerfOffsets& offsets)
{
    IpPerf perf;
    const std::pair<std::uint32_t, std::uint32_t*> reads[] = {
        {offsets.cycles, &perf.cycles},
        {offsets.ddrReadBytes, &perf.ddrReadBytes},
        {offsets.ddrWriteBytes, &perf.ddrWriteBytes},
        {offsets.frames, &perf.frames},
    };
    for (const auto& [offset, target] : reads) {
        auto value = window.read32(offset);
        if (!value)
            return fail(value.error());
        *target = *value;
    }
    return perf;
}

} // namespace camhead::drivers
