// First-fit sub-allocation and sysfs cache sync for one u-dma-buf.
#include "udmabuf_pool.hpp"

#include "sysfs.hpp"

#include <numeric>

namespace camhead::hal::linux {

UdmabufPool::UdmabufPool(std::string bufferName, std::string sysfsDir, MappedRegion mapping,
                         std::uint64_t physAddress)
    : bufferName_(std::move(bufferName)), sysfsDir_(std::move(sysfsDir)),
      mapping_(std::move(mapping)), physAddress_(physAddress)
{
}

Result<std::size_t> UdmabufPool::reserve(std::size_t size)
{
    if (size == 0)
        return fail(Errc::invalid_argument, bufferName_ + ": zero-size allocation");
    if (size > capacity())
        return fail(Errc::no_memory, bufferName_ + ": " + std::to_string(size) +
                                         " bytes exceed the whole buffer of " +
                                         std::to_string(capacity()));
    const std::size_t length = (size + alignment - 1) / alignment * alignment;

    std::lock_guard lock(mutex_);
    std::size_t candidate = 0;
    for (const auto& [offset, usedLength] : used_) {
        if (offset - candidate >= length)
            break;
        candidate = offset + usedLength;
    }
    if (candidate > capacity() || capacity() - candidate < length)
        return fail(Errc::no_memory, bufferName_ + ": no free range of " + std::to_string(length) +
                                         " bytes (" + std::to_string(bytesFreeLocked()) +
                                         " free in total)");
    used_.emplace(candidate, length);
    return candidate;
}

void UdmabufPool::release(std::size_t offset)
{
    std::lock_guard lock(mutex_);
    used_.erase(offset);
}

std::size_t UdmabufPool::bytesFree() const
{
    std::lock_guard lock(mutex_);
    return bytesFreeLocked();
}

std::size_t UdmabufPool::bytesFreeLocked() const
{
    const std::size_t used =
        std::accumulate(used_.begin(), used_.end(), std::size_t{0},
                        [](std::size_t sum, const auto& entry) { return sum + entry.second; });
    return used >= capacity() ? 0 : capacity() - used;
}

Status UdmabufPool::sync(std::size_t offset, std::size_t length, bool toDevice)
{
    if (length == 0)
        return ok();
    std::lock_guard lock(mutex_);
    const struct {
        const char* attribute;
        std::string value;
    } writes[] = {
        {"sync_offset", std::to_string(offset)},
        {"sync_size", std::to_string(length)},
        {"sync_direction", toDevice ? "1" : "2"},
        {toDevice ? "sync_for_device" : "sync_for_cpu", "1"},
    };
    for (const auto& write : writes) {
        if (auto status = sysfs::writeText(sysfsDir_ + "/" + write.attribute, write.value); !status)
            return fail(status.error().context(bufferName_));
    }
    return ok();
}

} // namespace camhead::hal::linux
