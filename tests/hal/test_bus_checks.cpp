// The HAL's own argument checks run before any backend sees an access.
#include "camhead/hal/gpio.hpp"
#include "camhead/hal/i2c.hpp"
#include "camhead/hal/mmio.hpp"
#include "camhead/hal/spi.hpp"

#include <catch2/catch.hpp>

#include <vector>

using namespace camhead;
using namespace camhead::hal;

namespace {

// Records what reaches the backend, so a test can prove a bad access never did.
class RecordingWindow final : public MmioWindow {
public:
    RecordingWindow() : MmioWindow("rec", 0x100, 0x4000'0000) {}
    std::vector<std::uint64_t> touched;

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override
    {
        touched.push_back(offset);
        return static_cast<std::uint32_t>(offset * 3);
    }
    Status doWrite32(std::uint64_t offset, std::uint32_t) override
    {
        touched.push_back(offset);
        return ok();
    }
};

class RecordingBus final : public I2cBus {
public:
    RecordingBus() : I2cBus("i2c-test") {}
    std::vector<std::vector<std::uint8_t>> writes;

private:
    Status doTransfer(std::span<I2cMessage> messages) override
    {
        for (auto& message : messages) {
            if (message.direction == I2cMessage::Direction::write)
                writes.emplace_back(message.data.begin(), message.data.end());
            else
                for (std::size_t i = 0; i < message.data.size(); ++i)
                    message.data[i] = static_cast<std::uint8_t>(0xa0 + i);
        }
        return ok();
    }
};

class NullSpi final : public SpiDevice {
public:
    NullSpi() : SpiDevice("spi-test", {}) {}

private:
    Status doConfigure(const SpiConfig&) override { return ok(); }
    Status doTransfer(std::span<const std::uint8_t>, std::span<std::uint8_t>) override
    {
        return ok();
    }
};

} // namespace

TEST_CASE("an unaligned MMIO access is refused before the backend", "[hal][mmio]")
{
    RecordingWindow window;
    auto value = window.read32(0x02);
    REQUIRE_FALSE(value);
    CHECK(value.error().code() == Errc::unaligned);
    CHECK(value.error().message() == "rec: read32 at offset 0x2 is not 32-bit aligned");
    CHECK(window.touched.empty());
}

TEST_CASE("an MMIO access past the window end is refused", "[hal][mmio]")
{
    RecordingWindow window;
    CHECK(window.read32(0xfc).has_value());
    auto status = window.write32(0x100, 1);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::out_of_window);
    CHECK(status.error().message() ==
          "rec: write32 at offset 0x100 is outside the window of 0x100 bytes");
    CHECK(window.touched == std::vector<std::uint64_t>{0xfc});
}

TEST_CASE("an I2C address above 0x7f is not a 7-bit address", "[hal][i2c]")
{
    RecordingBus bus;
    auto status = bus.write(0x80, std::vector<std::uint8_t>{1});
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::invalid_argument);
    CHECK(bus.writes.empty());
}

TEST_CASE("16-bit register writes are big-endian address then value", "[hal][i2c]")
{
    RecordingBus bus;
    REQUIRE(bus.writeReg16(0x10, 0x0160, 0x0d78, 2));
    REQUIRE(bus.writes.size() == 1);
    CHECK(bus.writes[0] == std::vector<std::uint8_t>{0x01, 0x60, 0x0d, 0x78});
    auto value = bus.readReg16(0x10, 0x0000, 2);
    REQUIRE(value);
    CHECK(*value == 0xa0a1);
}

TEST_CASE("a register value wider than its byte count is refused", "[hal][i2c]")
{
    RecordingBus bus;
    auto status = bus.writeReg16(0x10, 0x0100, 0x1ff, 1);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::invalid_argument);
}

TEST_CASE("SPI refuses mismatched full-duplex sizes and bad modes", "[hal][spi]")
{
    NullSpi spi;
    std::vector<std::uint8_t> tx(3), rx(2);
    CHECK(spi.transfer(tx, rx).error().code() == Errc::invalid_argument);
    CHECK(spi.configure({4, 1'000'000, 8}).error().code() == Errc::invalid_argument);
    CHECK(spi.configure({3, 10'000'000, 16}).has_value());
    CHECK(spi.config().mode == 3);
}
