// Volatile 32-bit register accesses through an mmap'ed region.
#include "camhead/hal/linux/mapped_window.hpp"

#include <cstdint>

namespace camhead::hal::linux {

MappedWindow::MappedWindow(std::string name, MappedRegion region, std::uint64_t physBase)
    : MmioWindow(std::move(name), region.size(), physBase), region_(std::move(region))
{
}

Result<std::unique_ptr<MappedWindow>> MappedWindow::create(std::string name, MappedRegion region,
                                                           std::uint64_t physBase)
{
    if (region.empty())
        return fail(Errc::invalid_argument, name + ": cannot make a window of an empty region");
    if (reinterpret_cast<std::uintptr_t>(region.data()) % sizeof(std::uint32_t) != 0)
        return fail(Errc::unaligned, name + ": window start is not 32-bit aligned");
    return std::make_unique<MappedWindow>(std::move(name), std::move(region), physBase);
}

volatile std::uint32_t* MappedWindow::word(std::uint64_t offset) const
{
    // MmioWindow has checked that offset is aligned and inside the region.
    void* address = region_.data() + offset;
    return static_cast<volatile std::uint32_t*>(address);
}

Result<std::uint32_t> MappedWindow::doRead32(std::uint64_t offset) { return *word(offset); }

Status MappedWindow::doWrite32(std::uint64_t offset, std::uint32_t value)
{
    *word(offset) = value;
    return ok();
}

} // namespace camhead::hal::linux
