// GPIO simulator: named lines, active-low, listeners, exclusive requests.
#include "camhead/hal/emu/gpio_sim.hpp"

#include <catch2/catch.hpp>

#include <vector>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::emu;

TEST_CASE("an active-low output drives the inverse physical level", "[emu][gpio]")
{
    GpioSim sim;
    REQUIRE(sim.addLine("gpiochip0", "CAM0_RESET_N", 1));
    auto line = sim.request({"gpiochip0", "CAM0_RESET_N", GpioDirection::output, true, 1, "test"});
    REQUIRE(line);
    CHECK(*sim.level("gpiochip0", "CAM0_RESET_N") == 0); // asserted reset = low
    REQUIRE((*line)->set(0));
    CHECK(*sim.level("gpiochip0", "CAM0_RESET_N") == 1);
    CHECK(*(*line)->get() == 0);
}

TEST_CASE("models hear every level change of a line", "[emu][gpio]")
{
    GpioSim sim;
    REQUIRE(sim.addLine("gpiochip0", "CAM0_PWR_EN"));
    std::vector<int> heard;
    REQUIRE(sim.listen("gpiochip0", "CAM0_PWR_EN", [&](int level) { heard.push_back(level); }));
    auto line = sim.request({"", "CAM0_PWR_EN", GpioDirection::output, false, 0, "test"});
    REQUIRE(line);
    REQUIRE((*line)->set(1));
    REQUIRE((*line)->set(1));
    REQUIRE((*line)->set(0));
    CHECK(heard == std::vector<int>{1, 0});
}

TEST_CASE("a line can be requested only once until released", "[emu][gpio]")
{
    GpioSim sim;
    REQUIRE(sim.addLine("gpiochip0", "TRIG"));
    {
        auto first = sim.request({"gpiochip0", "TRIG", GpioDirection::output, false, 0, "daemon"});
        REQUIRE(first);
        auto second = sim.request({"gpiochip0", "TRIG", GpioDirection::output, false, 0, "diag"});
        REQUIRE_FALSE(second);
        CHECK(second.error().code() == Errc::busy);
        CHECK(second.error().message() == "gpio: TRIG is already requested by daemon");
    }
    CHECK(sim.request({"gpiochip0", "TRIG", GpioDirection::input, false, 0, "diag"}));
}

TEST_CASE("unknown lines and chips are named in the error", "[emu][gpio]")
{
    GpioSim sim;
    REQUIRE(sim.addLine("gpiochip0", "A"));
    CHECK(sim.request({"gpiochip9", "A", GpioDirection::input, false, 0, "t"}).error().message() ==
          "gpio: no chip gpiochip9");
    CHECK(sim.request({"", "B", GpioDirection::input, false, 0, "t"}).error().message() ==
          "gpio: no line named B on any chip");
    CHECK_FALSE(sim.addLine("gpiochip0", "A"));
}

TEST_CASE("an input line cannot be set", "[emu][gpio]")
{
    GpioSim sim;
    REQUIRE(sim.addLine("gpiochip0", "HPD"));
    auto line = sim.request({"gpiochip0", "HPD", GpioDirection::input, false, 0, "t"});
    REQUIRE(line);
    CHECK((*line)->set(1).error().code() == Errc::invalid_argument);
}
