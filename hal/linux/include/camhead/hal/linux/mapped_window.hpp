// An MMIO window over an mmap'ed file region (UIO map, /dev/mem, memfd, file).
#pragma once

#include "camhead/hal/linux/mapped_region.hpp"
#include "camhead/hal/mmio.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace camhead::hal::linux {

// Every access is a single volatile 32-bit load or store, so the compiler
// neither merges, splits nor drops register accesses.
class MappedWindow : public MmioWindow {
public:
    // The window covers the whole region; offset 0 is region.data(), which
    // must be 4-byte aligned (create() checks, the constructor trusts).
    MappedWindow(std::string name, MappedRegion region, std::uint64_t physBase);

    // Errors: unaligned (region start not 32-bit aligned), invalid_argument (empty region).
    static Result<std::unique_ptr<MappedWindow>> create(std::string name, MappedRegion region,
                                                        std::uint64_t physBase);

    const MappedRegion& region() const { return region_; }

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override;
    Status doWrite32(std::uint64_t offset, std::uint32_t value) override;

    volatile std::uint32_t* word(std::uint64_t offset) const;

    MappedRegion region_;
};

} // namespace camhead::hal::linux
