// Virtual time and timers.
#include "camhead/hal/emu/virtual_clock.hpp"

namespace camhead::hal::emu {

void VirtualClock::advance(Nanos duration)
{
    if (duration > Nanos::zero())
        advanceTo(now_ + duration);
}

void VirtualClock::advanceTo(Nanos deadline)
{
    // A timer callback may schedule further timers; keep firing in order.
    while (!timers_.empty() && timers_.begin()->first.first <= deadline) {
        auto node = timers_.extract(timers_.begin());
        if (node.key().first > now_)
            now_ = node.key().first;
        node.mapped()();
    }
    if (deadline > now_)
        now_ = deadline;
}

VirtualClock::TimerId VirtualClock::at(Nanos when, std::function<void()> callback)
{
    const TimerId id = nextId_++;
    timers_.emplace(std::make_pair(when, id), std::move(callback));
    return id;
}

void VirtualClock::cancel(TimerId id)
{
    for (auto it = timers_.begin(); it != timers_.end(); ++it) {
        if (it->first.second == id) {
            timers_.erase(it);
            return;
        }
    }
}

Nanos VirtualClock::nextTimer() const
{
    return timers_.empty() ? Nanos::max() : timers_.begin()->first.first;
}

} // namespace camhead::hal::emu
