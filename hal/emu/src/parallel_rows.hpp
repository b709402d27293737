// Splits rows [0, count) into one contiguous band per core and runs them in parallel.
#pragma once

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace camhead::hal::emu {

// Calls band(begin, end, index) for up to `maxBands` contiguous bands of
// [0, count), the last on the calling thread. Results must not depend on the
// split (each band writes its own rows or its own partial result), so the
// output is the same for any core count.
template <typename Band>
void parallelRows(int count, unsigned maxBands, Band&& band)
{
    const unsigned bands = std::max(1u, std::min({std::thread::hardware_concurrency(), maxBands,
                                                  unsigned(std::max(count, 1))}));
    std::vector<std::thread> pool;
    pool.reserve(bands - 1);
    for (unsigned t = 0; t + 1 < bands; ++t)
        pool.emplace_back([&band, count, bands, t] {
            band(int(std::int64_t(count) * t / bands), int(std::int64_t(count) * (t + 1) / bands), t);
        });
    band(int(std::int64_t(count) * (bands - 1) / bands), count, bands - 1);
    for (auto& thread : pool)
        thread.join();
}

} // namespace camhead::hal::emu
