// An emulated interrupt line that waits in virtual time.
#pragma once

#include "camhead/hal/emu/virtual_clock.hpp"
#include "camhead/hal/event.hpp"

namespace camhead::hal::emu {

// Models raise() it; wait() lets virtual time run (firing the clock's timers,
// which is where models raise events) until an event or the timeout.
class EmuEvent final : public EventSource {
public:
    EmuEvent(std::string name, VirtualClock& clock) : EventSource(std::move(name)), clock_(clock) {}

    void raise();
    bool enabled() const { return enabled_; }
    std::uint32_t count() const { return count_; }

    Status enable() override;
    Result<std::uint32_t> wait(Nanos timeout) override;

private:
    VirtualClock& clock_;
    bool enabled_ = false;
    std::uint32_t pending_ = 0;
    std::uint32_t count_ = 0;
};

} // namespace camhead::hal::emu
