// libgpiod: lookups that fail the same everywhere; real lines where the machine has them.
#include "camhead/hal/linux/gpiod_provider.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <string>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::linux;

namespace {

bool anyGpioChip()
{
    std::error_code ec;
    const std::filesystem::directory_iterator dev("/dev", ec);
    return std::any_of(begin(dev), end(dev), [](const auto& entry) {
        return entry.path().filename().native().starts_with("gpiochip");
    });
}

// A free line to request on a test machine, from CAMHEAD_TEST_GPIO_LINE.
std::string testLine()
{
    const char* line = std::getenv("CAMHEAD_TEST_GPIO_LINE");
    return line != nullptr ? line : "";
}

} // namespace

TEST_CASE("a GPIO chip that does not exist is not found", "[hal_linux][gpio]")
{
    GpiodProvider provider;
    GpioRequest request;
    request.chip = "camhead-no-such-chip";
    request.line = "cam0-reset";
    auto line = provider.request(request);
    REQUIRE_FALSE(line);
    CHECK(line.error().code() == Errc::not_found);
    CHECK(line.error().message().starts_with("gpio: open chip 'camhead-no-such-chip': "));
}

TEST_CASE("a GPIO line name no chip has is not found and the error names it", "[hal_linux][gpio]")
{
    GpiodProvider provider;
    GpioRequest request;
    request.line = "camhead-no-such-line";
    request.direction = GpioDirection::input;
    auto line = provider.request(request);
    REQUIRE_FALSE(line);
    CHECK(line.error().code() == Errc::not_found);
    CHECK(line.error().message() == "gpio: line 'camhead-no-such-line': no such line on any chip");
}

TEST_CASE("a GPIO request without a line name or with a bad initial value is refused",
          "[hal_linux][gpio]")
{
    GpiodProvider provider;
    GpioRequest request;
    CHECK(provider.request(request).error().code() == Errc::invalid_argument);
    request.line = "cam0-reset";
    request.initialValue = 2;
    CHECK(provider.request(request).error().code() == Errc::invalid_argument);
}

TEST_CASE("a real GPIO line can be requested once, read, and released", "[hal_linux][gpio][hw]")
{
    const std::string name = testLine();
    if (!anyGpioChip() || name.empty()) {
        WARN("no gpiochip or CAMHEAD_TEST_GPIO_LINE unset; skipped");
        return;
    }
    GpiodProvider provider;
    GpioRequest request;
    request.line = name;
    request.direction = GpioDirection::input;
    request.consumer = "camhead-test";
    {
        auto line = provider.request(request);
        REQUIRE(line);
        auto value = (*line)->get();
        REQUIRE(value);
        CHECK((*value == 0 || *value == 1));
        auto again = provider.request(request);
        REQUIRE_FALSE(again);
        CHECK(again.error().code() == Errc::busy);
    }
    // Released by the destructor: it can be requested again.
    CHECK(provider.request(request));
}
