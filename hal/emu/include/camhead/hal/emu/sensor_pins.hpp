// The power and reset pins of an emulated sensor: the part answers once it is
// powered, out of reset, and its start-up delay after the reset's rising edge
// has passed. Shared by the IMX219 (XCLR) and CMV12000 (RESET_N) models.
#pragma once

#include "camhead/hal/clock.hpp"

namespace camhead::hal::emu {

class SensorPins {
public:
    // Both return true when the part's registers fall back to their reset values.
    bool setPower(int level)
    {
        powered_ = level != 0;
        if (powered_)
            return false;
        readyAt_ = Nanos::max();
        return true;
    }
    bool setReset(int level, Nanos now, Nanos startupDelay)
    {
        const bool high = level != 0;
        if (high && !resetHigh_)
            readyAt_ = now + startupDelay;
        resetHigh_ = high;
        if (high)
            return false;
        readyAt_ = Nanos::max();
        return true;
    }

    bool powered() const { return powered_; }
    bool ready(Nanos now) const { return powered_ && resetHigh_ && now >= readyAt_; }
    // Why the part does not answer, for bus errors.
    const char* notReady() const { return !powered_ ? "unpowered" : "held in reset or starting"; }

private:
    bool powered_ = false;
    bool resetHigh_ = false;
    Nanos readyAt_{Nanos::max()};
};

} // namespace camhead::hal::emu
