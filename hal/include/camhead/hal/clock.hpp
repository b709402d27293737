// Monotonic clock: the real one on a board, a virtual one in emulation.
#pragma once

#include <chrono>

namespace camhead::hal {

using Nanos = std::chrono::nanoseconds;

class Clock {
public:
    virtual ~Clock() = default;

    // Time since an arbitrary fixed origin; never goes backwards.
    virtual Nanos now() const = 0;
    // Block for at least `duration` (a virtual clock just advances).
    virtual void sleepFor(Nanos duration) = 0;
};

// CLOCK_MONOTONIC and nanosleep.
class SystemClock final : public Clock {
public:
    Nanos now() const override;
    void sleepFor(Nanos duration) override;
};

} // namespace camhead::hal
