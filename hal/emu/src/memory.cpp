// Emulated DDR and its DMA allocator.
#include "camhead/hal/emu/memory.hpp"

#include <algorithm>

#include <sys/mman.h>

namespace camhead::hal::emu {

EmuMemory::EmuMemory(std::uint64_t busBase, std::size_t size) : busBase_(busBase), size_(size)
{
    // MAP_NORESERVE: pages are committed only when a model touches them.
    void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE,
                   -1, 0);
    if (p != MAP_FAILED) { // NOLINT: MAP_FAILED is the kernel ABI's sentinel
        host_ = static_cast<std::uint8_t*>(p);
        // Frames and the LUT are megabytes each: transparent huge pages where the
        // kernel offers them (madvise mode) take one fault per 2 MiB instead of
        // per 4 KiB when a model first writes them. Advice only: ignored elsewhere.
#ifdef MADV_HUGEPAGE
        (void)madvise(p, size, MADV_HUGEPAGE);
#endif
    } else
        size_ = 0;
}

EmuMemory::~EmuMemory()
{
    if (host_)
        munmap(host_, size_);
}

Result<std::span<std::uint8_t>> EmuMemory::map(std::uint64_t busAddress, std::size_t length)
{
    if (busAddress < busBase_ || busAddress - busBase_ > size_ ||
        length > size_ - (busAddress - busBase_))
        return fail(Errc::out_of_window, "emulated DDR: " + std::to_string(length) +
                                             " bytes at " + hex(busAddress, 8) +
                                             " are outside " + hex(busBase_, 8) + "+" +
                                             hex(size_));
    return std::span<std::uint8_t>(host_ + (busAddress - busBase_), length);
}

Result<std::uint64_t> EmuMemory::allocate(std::size_t size, std::size_t alignment)
{
    if (size == 0)
        return fail(Errc::invalid_argument, "emulated DDR: zero-sized allocation");
    if (alignment == 0 || (alignment & (alignment - 1)) != 0)
        return fail(Errc::invalid_argument, "emulated DDR: alignment must be a power of two");
    auto alignUp = [alignment](std::uint64_t a) { return (a + alignment - 1) & ~(alignment - 1); };
    std::uint64_t candidate = alignUp(busBase_);
    for (const auto& [start, length] : allocations_) {
        if (candidate + size <= start)
            break;
        candidate = alignUp(std::max(candidate, start + length));
    }
    if (candidate + size > busBase_ + size_)
        return fail(Errc::no_memory, "emulated DDR: no room for " + std::to_string(size) +
                                         " bytes (" + std::to_string(bytesAllocated()) + " of " +
                                         std::to_string(size_) + " in use)");
    allocations_[candidate] = size;
    return candidate;
}

void EmuMemory::release(std::uint64_t busAddress) { allocations_.erase(busAddress); }

std::size_t EmuMemory::bytesAllocated() const
{
    std::size_t total = 0;
    for (const auto& [start, length] : allocations_)
        total += length;
    return total;
}

namespace {

class EmuDmaBuffer final : public DmaBuffer {
public:
    EmuDmaBuffer(std::string name, std::uint8_t* cpu, std::uint64_t bus, std::size_t size,
                 EmuMemory& memory)
        : DmaBuffer(std::move(name), cpu, bus, size), memory_(memory)
    {
    }
    ~EmuDmaBuffer() override { memory_.release(busAddress()); }

private:
    // Emulated DDR is coherent with the models; nothing to flush.
    Status doSync(SyncDirection, std::size_t, std::size_t) override { return ok(); }

    EmuMemory& memory_;
};

} // namespace

Result<std::unique_ptr<DmaBuffer>> EmuDmaAllocator::allocate(std::size_t size, std::string name)
{
    auto bus = memory_.allocate(size, alignment_);
    if (!bus)
        return fail(Error(bus.error()).context(name));
    auto bytes = memory_.map(*bus, size);
    if (!bytes)
        return fail(bytes.error());
    return std::unique_ptr<DmaBuffer>(
        std::make_unique<EmuDmaBuffer>(std::move(name), bytes->data(), *bus, size, memory_));
}

} // namespace camhead::hal::emu
