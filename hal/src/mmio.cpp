// Bounds and alignment checks shared by every MMIO backend.
#include "camhead/hal/mmio.hpp"

namespace camhead::hal {

Status MmioWindow::check(std::uint64_t offset, const char* what) const
{
    if (offset % 4 != 0)
        return fail(Errc::unaligned,
                    name_ + ": " + what + " at offset " + hex(offset) + " is not 32-bit aligned");
    if (offset > size_ - 4 || size_ < 4)
        return fail(Errc::out_of_window, name_ + ": " + what + " at offset " + hex(offset) +
                                             " is outside the window of " + hex(size_) + " bytes");
    return ok();
}

Result<std::uint32_t> MmioWindow::read32(std::uint64_t offset)
{
    if (auto status = check(offset, "read32"); !status)
        return fail(status.error());
    return doRead32(offset);
}

Status MmioWindow::write32(std::uint64_t offset, std::uint32_t value)
{
    if (auto status = check(offset, "write32"); !status)
        return status;
    return doWrite32(offset, value);
}

Status MmioWindow::update32(std::uint64_t offset, std::uint32_t mask, std::uint32_t value)
{
    auto current = read32(offset);
    if (!current)
        return fail(current.error());
    return write32(offset, (*current & ~mask) | (value & mask));
}

} // namespace camhead::hal
