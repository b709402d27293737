// Virtual time only moves when something spends it; timers fire in order.
#include "camhead/hal/emu/virtual_clock.hpp"

#include <catch2/catch.hpp>

#include <vector>

using namespace camhead::hal;
using namespace camhead::hal::emu;
using namespace std::chrono_literals;

TEST_CASE("virtual time starts at zero and advances only on request", "[emu][clock]")
{
    VirtualClock clock;
    CHECK(clock.now() == 0ns);
    clock.sleepFor(5ms);
    CHECK(clock.now() == 5ms);
    clock.advance(-1ms);
    CHECK(clock.now() == 5ms);
}

TEST_CASE("timers fire in time order, at their own time, while advancing", "[emu][clock]")
{
    VirtualClock clock;
    std::vector<std::pair<int, Nanos>> fired;
    clock.at(3ms, [&] { fired.push_back({3, clock.now()}); });
    clock.at(1ms, [&] { fired.push_back({1, clock.now()}); });
    auto cancelled = clock.at(2ms, [&] { fired.push_back({2, clock.now()}); });
    clock.cancel(cancelled);
    clock.advance(10ms);
    REQUIRE(fired.size() == 2);
    CHECK(fired[0] == std::pair<int, Nanos>{1, 1ms});
    CHECK(fired[1] == std::pair<int, Nanos>{3, 3ms});
    CHECK(clock.now() == 10ms);
}

TEST_CASE("a timer may schedule another timer that fires in the same advance", "[emu][clock]")
{
    VirtualClock clock;
    int ticks = 0;
    std::function<void()> tick = [&] {
        if (++ticks < 4)
            clock.at(clock.now() + 1ms, tick);
    };
    clock.at(1ms, tick);
    clock.advance(100ms);
    CHECK(ticks == 4);
}
