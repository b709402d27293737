// The interrupt of a UIO device as an EventSource.
#pragma once

#include "camhead/hal/event.hpp"
#include "camhead/hal/linux/unique_fd.hpp"

#include <cstdint>
#include <string>

namespace camhead::hal::linux {

// UIO ABI: writing an int32 1 to the device file unmasks the interrupt (the
// driver's irqcontrol; uio_pdrv_genirq masks it again in its handler, so call
// enable() before every wait), and read() of 4 bytes blocks until the next
// interrupt and returns the total interrupt count as a uint32.
class UioEvent final : public EventSource {
public:
    // `fd` is an open /dev/uioN (any fd with the same read/write protocol in tests).
    UioEvent(std::string name, UniqueFd fd);

    // Errors: unsupported (the driver has no irqcontrol), device_gone, io.
    Status enable() override;
    // A negative timeout waits forever. Errors: timeout, device_gone, io.
    Result<std::uint32_t> wait(Nanos timeout) override;

    int fd() const { return fd_.get(); }

private:
    Result<bool> pollReadable(Nanos timeout);

    UniqueFd fd_;
};

} // namespace camhead::hal::linux
