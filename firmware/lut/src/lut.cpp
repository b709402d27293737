// Contribution packing and the blend mode names.
#include "camhead/lut/lut.hpp"

#include <mutex>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace camhead::lut {

namespace {

constexpr std::size_t kHugePage = std::size_t(2) << 20;
constexpr std::size_t kHugeThreshold = std::size_t(4) << 20;

// The last big table freed, kept for the next allocation of the same size:
// a rebuild (recalibration, another grid of the same size, the benchmark's
// iterations) reuses its pages instead of faulting 134 MB in afresh, which
// costs as much as a fifth of a build on a virtualized core. MADV_FREE lets
// the kernel reclaim the pages under memory pressure meanwhile, so keeping it
// costs no memory that something else needs.
struct TableCache {
    std::mutex mutex;
    void* block = nullptr;
    std::size_t bytes = 0; // rounded to huge pages
};

TableCache& tableCache()
{
    static TableCache cache;
    return cache;
}

} // namespace

void* allocateTable(std::size_t bytes)
{
    if (bytes < kHugeThreshold)
        return ::operator new(bytes);
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    {
        auto& cache = tableCache();
        const std::lock_guard lock(cache.mutex);
        if (cache.block && cache.bytes == rounded)
            return std::exchange(cache.block, nullptr);
    }
    void* block = ::operator new(rounded, std::align_val_t(kHugePage));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    ::madvise(block, rounded, MADV_HUGEPAGE); // advice only: failure changes nothing
#endif
    return block;
}

void freeTable(void* block, std::size_t bytes) noexcept
{
    if (bytes < kHugeThreshold) {
        ::operator delete(block);
        return;
    }
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
#if defined(__linux__) && defined(MADV_FREE)
    ::madvise(block, rounded, MADV_FREE); // advice only: failure keeps the pages resident
#endif
    auto& cache = tableCache();
    void* previous = nullptr;
    {
        const std::lock_guard lock(cache.mutex);
        previous = std::exchange(cache.block, block);
        cache.bytes = rounded;
    }
    if (previous)
        ::operator delete(previous, std::align_val_t(kHugePage));
}

std::string_view blendModeName(BlendMode mode)
{
    switch (mode) {
    case BlendMode::nearest: return "nearest";
    case BlendMode::feather: return "feather";
    case BlendMode::gaussian: return "gaussian";
    }
    return "?";
}

std::optional<BlendMode> blendModeFromName(std::string_view name)
{
    for (auto mode : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian})
        if (blendModeName(mode) == name)
            return mode;
    return std::nullopt;
}

Contribution Contribution::unpack(std::uint64_t word)
{
    namespace e = lutfmt::entry;
    Contribution c;
    c.x = static_cast<std::uint16_t>(e::X::get(word));
    c.y = static_cast<std::uint16_t>(e::Y::get(word));
    c.camera = static_cast<std::uint8_t>(e::CAMERA::get(word));
    c.rangeTerm = e::RANGE::get(word) != 0;
    c.weight = static_cast<std::uint16_t>(e::WEIGHT::get(word));
    c.gain = static_cast<std::uint16_t>(e::GAIN::get(word));
    return c;
}

} // namespace camhead::lut
