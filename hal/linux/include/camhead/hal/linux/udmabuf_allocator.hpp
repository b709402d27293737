// DMA buffers cut out of one preallocated u-dma-buf (/dev/udmabufN).
#pragma once

#include "camhead/hal/dma.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace camhead::hal::linux {

class UdmabufPool;

struct UdmabufOptions {
    std::string sysfsRoot = "/sys/class/u-dma-buf";
    std::string devRoot = "/dev";
    // true: a cached CPU mapping, made coherent by the sync calls (the fast
    // choice for frame buffers the CPU reads). false: open with O_SYNC, which
    // gives an uncached mapping under the driver's default sync_mode; the sync
    // calls are still made (cheap, and they order the CPU's writes).
    bool cached = true;
};

// u-dma-buf buffers are reserved by the device tree (or u-dma-buf-mgr) at
// boot, so this allocator owns one of them and sub-allocates first-fit in
// 4096-byte-aligned pieces. Buffers may outlive the allocator.
class UdmabufAllocator final : public DmaAllocator {
public:
    // Read <sysfsRoot>/<bufferName>/{phys_addr,size} and mmap <devRoot>/<bufferName>.
    // Errors: not_found, parse (malformed attribute), invalid_argument, io.
    static Result<std::unique_ptr<UdmabufAllocator>> open(std::string_view bufferName,
                                                          const UdmabufOptions& options = {});
    ~UdmabufAllocator() override;

    // Errors: invalid_argument (zero size), no_memory.
    Result<std::unique_ptr<DmaBuffer>> allocate(std::size_t size, std::string name) override;

    const std::string& bufferName() const;
    std::uint64_t physAddress() const;
    std::size_t capacity() const;
    std::size_t bytesFree() const;

private:
    explicit UdmabufAllocator(std::shared_ptr<UdmabufPool> pool);

    std::shared_ptr<UdmabufPool> pool_;
};

} // namespace camhead::hal::linux
