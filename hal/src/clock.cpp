// The system monotonic clock.
#include "camhead/hal/clock.hpp"

#include <cerrno>
#include <ctime>

namespace camhead::hal {

Nanos SystemClock::now() const
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return std::chrono::seconds(ts.tv_sec) + Nanos(ts.tv_nsec);
}

void SystemClock::sleepFor(Nanos duration)
{
    if (duration <= Nanos::zero())
        return;
    const auto secs = std::chrono::duration_cast<std::chrono::seconds>(duration);
    timespec request{static_cast<time_t>(secs.count()), static_cast<long>((duration - secs).count())};
    timespec remaining{};
    while (nanosleep(&request, &remaining) != 0 && errno == EINTR)
        request = remaining;
}

} // namespace camhead::hal
