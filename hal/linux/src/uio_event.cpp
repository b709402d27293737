// UIO interrupts: unmask by writing 1, wait with poll(), read the count.
#include "camhead/hal/linux/uio_event.hpp"

#include "os_error.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <limits>
#include <poll.h>
#include <unistd.h>

namespace camhead::hal::linux {

namespace {

// poll() takes milliseconds; round up so a short timeout never becomes 0.
int pollMillis(Nanos timeout)
{
    if (timeout < Nanos::zero())
        return -1;
    const auto millis = std::chrono::ceil<std::chrono::milliseconds>(timeout).count();
    return millis > std::numeric_limits<int>::max() ? std::numeric_limits<int>::max()
                                                    : static_cast<int>(millis);
}

Errc uioErrc(int err)
{
    // uio_write returns ENOSYS without irqcontrol; EIO/ENODEV once the device is unregistered.
    switch (err) {
    case ENOSYS: return Errc::unsupported;
    case EIO:
    case ENODEV: return Errc::device_gone;
    default: return errcFromErrno(err);
    }
}

} // namespace

UioEvent::UioEvent(std::string name, UniqueFd fd) : EventSource(std::move(name)), fd_(std::move(fd))
{
}

Status UioEvent::enable()
{
    const std::int32_t unmask = 1;
    ssize_t n = 0;
    do
        n = ::write(fd_.get(), &unmask, sizeof unmask);
    while (n < 0 && errno == EINTR);
    if (n < 0)
        return fail(osError(uioErrc(errno), name() + ": enable interrupt", errno));
    if (n != sizeof unmask)
        return fail(Errc::io, name() + ": enable interrupt: short write");
    return ok();
}

Result<bool> UioEvent::pollReadable(Nanos timeout)
{
    using Clock = std::chrono::steady_clock;
    const bool forever = timeout < Nanos::zero();
    const auto deadline = Clock::now() + (forever ? Nanos::zero() : timeout);
    for (;;) {
        pollfd entry{fd_.get(), POLLIN, 0};
        const Nanos remaining =
            forever ? Nanos(-1) : std::max(Nanos::zero(), deadline - Clock::now());
        const int ready = ::poll(&entry, 1, pollMillis(remaining));
        if (ready < 0) {
            if (errno == EINTR)
                continue;
            return fail(osError(name() + ": poll", errno));
        }
        if (ready == 0)
            return false;
        if ((entry.revents & POLLIN) != 0)
            return true;
        // uio_poll reports POLLERR for a device without an interrupt or one that is gone.
        return fail(Errc::device_gone,
                    name() + ": poll reported " +
                        ((entry.revents & POLLNVAL) != 0 ? "an invalid descriptor"
                                                         : "an error or hang-up") +
                        " (device removed, or no interrupt)");
    }
}

Result<std::uint32_t> UioEvent::wait(Nanos timeout)
{
    auto readable = pollReadable(timeout);
    if (!readable)
        return fail(readable.error());
    if (!*readable)
        return fail(
            Errc::timeout,
            name() + ": no interrupt within " +
                std::to_string(std::chrono::ceil<std::chrono::milliseconds>(timeout).count()) +
                " ms");
    std::uint32_t count = 0;
    ssize_t n = 0;
    do
        n = ::read(fd_.get(), &count, sizeof count);
    while (n < 0 && errno == EINTR);
    if (n < 0)
        return fail(osError(uioErrc(errno), name() + ": read interrupt count", errno));
    if (n == 0)
        return fail(Errc::device_gone, name() + ": device closed");
    if (n != sizeof count)
        return fail(Errc::io, name() + ": short read of the interrupt count (" + std::to_string(n) +
                                  " bytes)");
    return count;
}

} // namespace camhead::hal::linux
