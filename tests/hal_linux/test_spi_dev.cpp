// spidev: transfer packing without hardware; a real device where one exists.
#include "camhead/hal/linux/spi_dev_device.hpp"
#include "temp_dir.hpp"

#include <array>
#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::linux;
using camhead::test::TempDir;

TEST_CASE("a SPI transfer packs both buffers as u64 pointers with the configured clock",
          "[hal_linux][spi]")
{
    std::array<std::uint8_t, 4> tx{0x9f, 0, 0, 0};
    std::array<std::uint8_t, 4> rx{};
    const SpiConfig config{3, 12'500'000, 16};
    auto transfer = packSpiTransfer(tx, rx, config);
    REQUIRE(transfer);
    CHECK(transfer->tx_buf == reinterpret_cast<std::uintptr_t>(tx.data()));
    CHECK(transfer->rx_buf == reinterpret_cast<std::uintptr_t>(rx.data()));
    CHECK(transfer->len == 4);
    CHECK(transfer->speed_hz == 12'500'000);
    CHECK(transfer->bits_per_word == 16);
    CHECK(transfer->delay_usecs == 0);
    CHECK(transfer->cs_change == 0);
    CHECK(transfer->tx_nbits == 0);
    CHECK(transfer->rx_nbits == 0);
}

TEST_CASE("a SPI transfer with different tx and rx sizes is refused", "[hal_linux][spi]")
{
    std::array<std::uint8_t, 3> tx{};
    std::array<std::uint8_t, 2> rx{};
    auto transfer = packSpiTransfer(tx, rx, {});
    REQUIRE_FALSE(transfer);
    CHECK(transfer.error().code() == Errc::invalid_argument);
}

TEST_CASE("the spidev transfer struct has the kernel ABI's size", "[hal_linux][spi]")
{
    // Same layout for 32- and 64-bit userspace; a wrong size means a wrong ioctl number.
    CHECK(sizeof(spi_ioc_transfer) == 32);
}

TEST_CASE("opening a SPI device that does not exist is not found", "[hal_linux][spi]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto spi = SpiDevDevice::open(dir / "spidev0.0");
    REQUIRE_FALSE(spi);
    CHECK(spi.error().code() == Errc::not_found);
    CHECK(spi.error().message() ==
          "spi: open " + dir / "spidev0.0" + ": No such file or directory");
}

TEST_CASE("a file that is not a spidev node fails to take the mode", "[hal_linux][spi]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.createFile("spidev0.0", 0);
    auto spi = SpiDevDevice::open(dir / "spidev0.0");
    REQUIRE_FALSE(spi);
    CHECK(spi.error().code() == Errc::io);
    // ENOTTY from a kernel, ENOSYS from qemu-user (it does not forward unknown ioctls).
    const auto& message = spi.error().message();
    CHECK((message == "spidev0.0: SPI_IOC_WR_MODE 0: Inappropriate ioctl for device" ||
           message == "spidev0.0: SPI_IOC_WR_MODE 0: Function not implemented"));
}

TEST_CASE("a real spidev device takes a configuration and a transfer", "[hal_linux][spi][hw]")
{
    const char* path = "/dev/spidev0.0";
    if (!std::filesystem::exists(path)) {
        WARN("no " << path << " on this machine; skipped");
        return;
    }
    auto spi = SpiDevDevice::open(path, {0, 1'000'000, 8});
    REQUIRE(spi);
    std::array<std::uint8_t, 4> tx{0x9f, 0, 0, 0};
    std::array<std::uint8_t, 4> rx{};
    CHECK((*spi)->transfer(tx, rx));
    CHECK((*spi)->configure({3, 500'000, 8}));
    CHECK((*spi)->config().mode == 3);
}
