// One sub-allocation of a u-dma-buf.
#include "udmabuf_buffer.hpp"

#include "udmabuf_pool.hpp"

namespace camhead::hal::linux {

UdmabufBuffer::UdmabufBuffer(std::string name, std::shared_ptr<UdmabufPool> pool,
                             std::size_t offset, std::size_t size)
    : DmaBuffer(std::move(name), pool->cpu(offset), pool->physAddress() + offset, size),
      pool_(std::move(pool)), offset_(offset)
{
}

UdmabufBuffer::~UdmabufBuffer() { pool_->release(offset_); }

Status UdmabufBuffer::doSync(SyncDirection direction, std::size_t offset, std::size_t length)
{
    // DmaBuffer has checked the range against this buffer; the driver wants
    // offsets from the start of the whole u-dma-buf.
    auto status = pool_->sync(offset_ + offset, length, direction == SyncDirection::toDevice);
    if (!status)
        return fail(status.error().context(this->name()));
    return ok();
}

} // namespace camhead::hal::linux
