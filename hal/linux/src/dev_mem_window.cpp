// Physical memory windows through /dev/mem.
#include "camhead/hal/linux/dev_mem_window.hpp"

#include "camhead/hal/linux/unique_fd.hpp"

#include <fcntl.h>
#include <limits>

namespace camhead::hal::linux {

Result<std::unique_ptr<DevMemWindow>> DevMemWindow::open(std::string name,
                                                         std::uint64_t physAddress,
                                                         std::uint64_t size,
                                                         const std::string& devMemPath)
{
    if (physAddress % 4 != 0)
        return fail(Errc::unaligned,
                    name + ": physical address " + hex(physAddress) + " is not 32-bit aligned");
    if (size == 0 || size > std::numeric_limits<std::size_t>::max())
        return fail(Errc::invalid_argument,
                    name + ": window size " + hex(size) + " cannot be mapped");
    // O_SYNC makes the kernel map the range uncached even if it is RAM.
    auto fd = UniqueFd::open(devMemPath, O_RDWR | O_SYNC | O_CLOEXEC, "devmem");
    if (!fd)
        return fail(fd.error().context(name));
    auto region = MappedRegion::map(fd->get(), physAddress, static_cast<std::size_t>(size),
                                    "devmem: " + devMemPath);
    if (!region)
        return fail(region.error().context(name));
    return std::unique_ptr<DevMemWindow>(
        new DevMemWindow(std::move(name), std::move(*region), physAddress));
}

} // namespace camhead::hal::linux
