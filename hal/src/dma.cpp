// Range checks on top of the DMA cache-sync hook.
#include "camhead/hal/dma.hpp"

namespace camhead::hal {

Status DmaBuffer::checkRange(std::size_t offset, std::size_t length) const
{
    if (offset > size_ || length > size_ - offset)
        return fail(Errc::out_of_window, name_ + ": sync of " + std::to_string(length) +
                                             " bytes at " + std::to_string(offset) +
                                             " exceeds the buffer of " + std::to_string(size_));
    return ok();
}

Status DmaBuffer::syncForDevice(std::size_t offset, std::size_t length)
{
    if (auto status = checkRange(offset, length); !status)
        return status;
    return doSync(SyncDirection::toDevice, offset, length);
}

Status DmaBuffer::syncForCpu(std::size_t offset, std::size_t length)
{
    if (auto status = checkRange(offset, length); !status)
        return status;
    return doSync(SyncDirection::toCpu, offset, length);
}

} // namespace camhead::hal
