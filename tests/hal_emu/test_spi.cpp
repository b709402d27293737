// Emulated SPI: configuration checks by the model, bus time, faults.
#include "camhead/hal/emu/spi_model.hpp"

#include <catch2/catch.hpp>

#include <array>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::emu;
using namespace std::chrono_literals;

namespace {

// Echoes each byte plus one, one clock late (like a shift register), mode 0 only.
class ShiftModel final : public SpiDeviceModel {
public:
    std::string modelName() const override { return "shift"; }
    Status spiCheckConfig(const SpiConfig& config) override
    {
        if (config.mode != 0)
            return fail(Errc::refused, "mode " + std::to_string(config.mode) + " not supported");
        return ok();
    }
    Status spiTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) override
    {
        std::uint8_t previous = 0;
        for (std::size_t i = 0; i < tx.size(); ++i) {
            rx[i] = previous;
            previous = static_cast<std::uint8_t>(tx[i] + 1);
        }
        return ok();
    }
};

} // namespace

TEST_CASE("a SPI transfer is full duplex through the model", "[emu][spi]")
{
    VirtualClock clock;
    EmuSpiDevice spi("spi0.0", {0, 10'000'000, 8}, std::make_shared<ShiftModel>(), clock);
    std::array<std::uint8_t, 3> tx{1, 2, 3}, rx{};
    REQUIRE(spi.transfer(tx, rx));
    CHECK(rx == std::array<std::uint8_t, 3>{0, 2, 3});
    // 24 bits at 10 MHz plus chip-select overhead.
    CHECK(spi.busyTime() == 2400ns + EmuSpiDevice::csOverhead);
    CHECK(clock.now() == spi.busyTime());
}

TEST_CASE("the model refuses a SPI mode the part does not support", "[emu][spi]")
{
    VirtualClock clock;
    EmuSpiDevice spi("spi0.0", {0, 10'000'000, 8}, std::make_shared<ShiftModel>(), clock);
    auto status = spi.configure({3, 10'000'000, 8});
    REQUIRE_FALSE(status);
    CHECK(status.error().message() == "spi0.0: shift: mode 3 not supported");
    CHECK(spi.config().mode == 0);
}

TEST_CASE("a silent SPI device reads as all ones", "[emu][spi][fault]")
{
    VirtualClock clock;
    EmuSpiDevice spi("spi0.0", {0, 1'000'000, 8}, std::make_shared<ShiftModel>(), clock);
    spi.setFaultHook([](std::span<const std::uint8_t>) { return SpiFault::no_response; });
    std::array<std::uint8_t, 2> tx{5, 6}, rx{};
    REQUIRE(spi.transfer(tx, rx));
    CHECK(rx == std::array<std::uint8_t, 2>{0xff, 0xff});
}
