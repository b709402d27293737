// Emulated physical memory (DDR) with a DMA buffer allocator.
#pragma once

#include "camhead/hal/dma.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>

namespace camhead::hal::emu {

// A range of bus addresses backed by lazily committed host memory. Models
// (receivers, stitcher, scanout) reach buffers by bus address with map().
class EmuMemory {
public:
    EmuMemory(std::uint64_t busBase, std::size_t size);
    ~EmuMemory();
    EmuMemory(const EmuMemory&) = delete;
    EmuMemory& operator=(const EmuMemory&) = delete;

    std::uint64_t busBase() const { return busBase_; }
    std::size_t size() const { return size_; }

    // Bytes at [busAddress, busAddress + length); out_of_window outside.
    Result<std::span<std::uint8_t>> map(std::uint64_t busAddress, std::size_t length);

    // First-fit allocation, `alignment` a power of two.
    Result<std::uint64_t> allocate(std::size_t size, std::size_t alignment);
    void release(std::uint64_t busAddress);
    std::size_t bytesAllocated() const;

private:
    std::uint64_t busBase_;
    std::size_t size_;
    std::uint8_t* host_ = nullptr;
    std::map<std::uint64_t, std::size_t> allocations_; // bus address -> size
};

class EmuDmaAllocator final : public DmaAllocator {
public:
    explicit EmuDmaAllocator(EmuMemory& memory, std::size_t alignment = 4096)
        : memory_(memory), alignment_(alignment)
    {
    }
    Result<std::unique_ptr<DmaBuffer>> allocate(std::size_t size, std::string name) override;

private:
    EmuMemory& memory_;
    std::size_t alignment_;
};

} // namespace camhead::hal::emu
