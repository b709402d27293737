// One sub-allocation of a u-dma-buf, returned to its pool when destroyed.
#pragma once

#include "camhead/hal/dma.hpp"

#include <cstddef>
#include <memory>
#include <string>

namespace camhead::hal::linux {

class UdmabufPool;

class UdmabufBuffer final : public DmaBuffer {
public:
    UdmabufBuffer(std::string name, std::shared_ptr<UdmabufPool> pool, std::size_t offset,
                  std::size_t size);
    ~UdmabufBuffer() override;

    std::size_t poolOffset() const { return offset_; }

private:
    Status doSync(SyncDirection direction, std::size_t offset, std::size_t length) override;

    std::shared_ptr<UdmabufPool> pool_;
    std::size_t offset_;
};

} // namespace camhead::hal::linux
