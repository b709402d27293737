// Sub-allocating DMA buffers out of one u-dma-buf.
#include "camhead/hal/linux/udmabuf_allocator.hpp"

#include "camhead/hal/linux/unique_fd.hpp"
#include "sysfs.hpp"
#include "udmabuf_buffer.hpp"
#include "udmabuf_pool.hpp"

#include <fcntl.h>
#include <limits>

namespace camhead::hal::linux {

UdmabufAllocator::UdmabufAllocator(std::shared_ptr<UdmabufPool> pool) : pool_(std::move(pool)) {}

UdmabufAllocator::~UdmabufAllocator() = default;

Result<std::unique_ptr<UdmabufAllocator>> UdmabufAllocator::open(std::string_view bufferName,
                                                                 const UdmabufOptions& options)
{
    const std::string name(bufferName);
    if (name.empty() || name.find('/') != std::string::npos)
        return fail(Errc::invalid_argument, "udmabuf: '" + name + "' is not a buffer name");
    const std::string sysfsDir = options.sysfsRoot + "/" + name;

    auto phys = sysfs::readU64(sysfsDir + "/phys_addr");
    if (!phys)
        return fail(phys.error().context("udmabuf"));
    auto size = sysfs::readU64(sysfsDir + "/size");
    if (!size)
        return fail(size.error().context("udmabuf"));
    if (*size == 0 || *size > std::numeric_limits<std::size_t>::max())
        return fail(Errc::invalid_argument,
                    "udmabuf: " + name + ": size " + std::to_string(*size) + " cannot be mapped");
    if (*phys % UdmabufPool::alignment != 0)
        return fail(Errc::invalid_argument,
                    "udmabuf: " + name + ": phys_addr " + hex(*phys) + " is not 4096-aligned");

    const int flags = O_RDWR | O_CLOEXEC | (options.cached ? 0 : O_SYNC);
    auto fd = UniqueFd::open(options.devRoot + "/" + name, flags, "udmabuf");
    if (!fd)
        return fail(fd.error());
    auto mapping = MappedRegion::map(fd->get(), 0, static_cast<std::size_t>(*size),
                                     "udmabuf: " + options.devRoot + "/" + name);
    if (!mapping)
        return fail(mapping.error());
    auto pool = std::make_shared<UdmabufPool>(name, sysfsDir, std::move(*mapping), *phys);
    return std::unique_ptr<UdmabufAllocator>(new UdmabufAllocator(std::move(pool)));
}

Result<std::unique_ptr<DmaBuffer>> UdmabufAllocator::allocate(std::size_t size, std::string name)
{
    auto offset = pool_->reserve(size);
    if (!offset)
        return fail(offset.error().context(name));
    return std::make_unique<UdmabufBuffer>(std::move(name), pool_, *offset, size);
}

const std::string& UdmabufAllocator::bufferName() const { return pool_->bufferName(); }
std::uint64_t UdmabufAllocator::physAddress() const { return pool_->physAddress(); }
std::size_t UdmabufAllocator::capacity() const { return pool_->capacity(); }
std::size_t UdmabufAllocator::bytesFree() const { return pool_->bytesFree(); }

} // namespace camhead::hal::linux
