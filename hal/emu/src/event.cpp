// Emulated interrupt line with UIO semantics (masked again after each event).
#include "camhead/hal/emu/event.hpp"

namespace camhead::hal::emu {

void EmuEvent::raise() { ++pending_; }

Status EmuEvent::enable()
{
    enabled_ = true;
    return ok();
}

Result<std::uint32_t> EmuEvent::wait(Nanos timeout)
{
    const Nanos deadline = clock_.now() + timeout;
    while (!(enabled_ && pending_ > 0)) {
        const Nanos next = clock_.nextTimer();
        if (next > deadline) {
            clock_.advanceTo(deadline);
            return fail(Errc::timeout, name() + ": no event within " +
                                           std::to_string(timeout.count() / 1000) + " us" +
                                           (enabled_ ? "" : " (interrupt not enabled)"));
        }
        clock_.advanceTo(next);
    }
    // Like uio_pdrv_genirq: delivering an event masks the line until enable().
    pending_ = 0;
    enabled_ = false;
    return ++count_;
}

} // namespace camhead::hal::emu
