// The emulated MMIO window.
#include "camhead/hal/emu/mmio_model.hpp"

namespace camhead::hal::emu {

Result<std::uint32_t> EmuMmioWindow::doRead32(std::uint64_t offset)
{
    auto value = model_.mmioRead(offset);
    if (logging_)
        log_.push_back({MmioAccess::Kind::read, offset, value ? *value : 0u, value.has_value()});
    if (!value)
        return fail(Error(value.error()).context(name()));
    return value;
}

Status EmuMmioWindow::doWrite32(std::uint64_t offset, std::uint32_t value)
{
    auto status = model_.mmioWrite(offset, value);
    if (logging_)
        log_.push_back({MmioAccess::Kind::write, offset, value, status.has_value()});
    if (!status)
        return fail(Error(status.error()).context(name()));
    return status;
}

} // namespace camhead::hal::emu
