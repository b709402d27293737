// Runs rows [0, count) on every core, in chunks taken as each core gets free.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace camhead::hal::emu {

// Calls band(begin, end, worker) for chunks of [0, count) from up to `maxWorkers`
// workers, one of them the calling thread. The chunks are claimed in turn, so a
// core another process holds does not make the others wait for a fixed share of
// its rows. Results must not depend on which worker takes which chunk (each row
// written on its own, integer partial results per worker added up afterwards),
// so the output is the same for any core count and any scheduling.
template <typename Band>
void parallelRows(int count, unsigned maxWorkers, Band&& band)
{
    const unsigned workers = std::max(1u, std::min({std::thread::hardware_concurrency(), maxWorkers,
                                                    unsigned(std::max(count, 1))}));
    const int grain = std::max(1, count / int(workers * 16));
    std::atomic<int> next{0};
    auto work = [&band, &next, count, grain](unsigned worker) {
        for (int begin = next.fetch_add(grain); begin < count; begin = next.fetch_add(grain))
            band(begin, std::min(begin + grain, count), worker);
    };
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    for (unsigned t = 0; t + 1 < workers; ++t)
        pool.emplace_back(work, t);
    work(workers - 1);
    for (auto& thread : pool)
        thread.join();
}

} // namespace camhead::hal::emu
