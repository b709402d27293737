// Emulated interrupts wait in virtual time with UIO masking semantics.
#include "camhead/hal/emu/event.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;
using namespace std::chrono_literals;

TEST_CASE("waiting runs virtual time until a model raises the event", "[emu][event]")
{
    VirtualClock clock;
    EmuEvent irq("stitcher", clock);
    clock.at(16ms, [&] { irq.raise(); });
    REQUIRE(irq.enable());
    auto count = irq.wait(100ms);
    REQUIRE(count);
    CHECK(*count == 1);
    CHECK(clock.now() == 16ms);
}

TEST_CASE("a wait without an event times out at the deadline", "[emu][event]")
{
    VirtualClock clock;
    EmuEvent irq("camrx0", clock);
    REQUIRE(irq.enable());
    auto count = irq.wait(5ms);
    REQUIRE_FALSE(count);
    CHECK(count.error().code() == Errc::timeout);
    CHECK(clock.now() == 5ms);
}

TEST_CASE("an event is masked after delivery until enabled again", "[emu][event]")
{
    VirtualClock clock;
    EmuEvent irq("sysid", clock);
    REQUIRE(irq.enable());
    irq.raise();
    REQUIRE(irq.wait(1ms));
    irq.raise();
    auto masked = irq.wait(1ms);
    REQUIRE_FALSE(masked);
    CHECK(masked.error().message() == "sysid: no event within 1000 us (interrupt not enabled)");
    REQUIRE(irq.enable());
    CHECK(*irq.wait(1ms) == 2);
}
