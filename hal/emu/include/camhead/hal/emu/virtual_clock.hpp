// Virtual time for the emulated head: advances only when something spends time.
#pragma once

#include "camhead/hal/clock.hpp"

#include <cstdint>
#include <functional>
#include <map>

namespace camhead::hal::emu {

// Deterministic clock. sleepFor() and bus transfers advance it; timers
// scheduled with at() fire, in time order, while it advances past them.
class VirtualClock final : public Clock {
public:
    using TimerId = std::uint64_t;

    Nanos now() const override { return now_; }
    void sleepFor(Nanos duration) override { advance(duration); }

    void advance(Nanos duration);
    void advanceTo(Nanos deadline);

    // Run `callback` when the clock reaches `when` (immediately on the next
    // advance if `when` is already past).
    TimerId at(Nanos when, std::function<void()> callback);
    void cancel(TimerId id);
    // Time of the earliest pending timer, or Nanos::max() when none.
    Nanos nextTimer() const;

private:
    Nanos now_{0};
    TimerId nextId_ = 1;
    // Ordered by (time, id) so equal times fire in scheduling order.
    std::map<std::pair<Nanos, TimerId>, std::function<void()>> timers_;
};

} // namespace camhead::hal::emu
