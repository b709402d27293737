// i2c-dev: message packing and errno mapping without hardware; a real bus where one exists.
#include "camhead/hal/linux/i2c_dev_bus.hpp"
#include "temp_dir.hpp"

#include <array>
#include <catch2/catch.hpp>
#include <cerrno>
#include <filesystem>
#include <vector>

using namespace camhead;
using namespace camhead::hal;
using namespace camhead::hal::linux;
using camhead::test::TempDir;

TEST_CASE("a register read packs a write and a read message with I2C_M_RD", "[hal_linux][i2c]")
{
    std::array<std::uint8_t, 2> reg{0x01, 0x60};
    std::array<std::uint8_t, 3> value{};
    std::array messages{I2cMessage::write(0x10, reg), I2cMessage::read(0x10, value)};
    std::vector<i2c_msg> packed;
    REQUIRE(packI2cMessages(messages, packed));
    REQUIRE(packed.size() == 2);
    CHECK(packed[0].addr == 0x10);
    CHECK(packed[0].flags == 0);
    CHECK(packed[0].len == 2);
    CHECK(packed[0].buf == reg.data());
    CHECK(packed[1].addr == 0x10);
    CHECK(packed[1].flags == I2C_M_RD);
    CHECK(packed[1].len == 3);
    CHECK(packed[1].buf == value.data());
}

TEST_CASE("packing replaces what the output vector held", "[hal_linux][i2c]")
{
    std::array<std::uint8_t, 1> byte{0};
    std::array messages{I2cMessage::write(0x36, byte)};
    std::vector<i2c_msg> packed(5);
    REQUIRE(packI2cMessages(messages, packed));
    REQUIRE(packed.size() == 1);
    CHECK(packed[0].addr == 0x36);
}

TEST_CASE("a transfer of more than 42 messages is refused", "[hal_linux][i2c]")
{
    std::array<std::uint8_t, 1> byte{0};
    std::vector<I2cMessage> messages(42, I2cMessage::write(0x10, byte));
    std::vector<i2c_msg> packed;
    CHECK(packI2cMessages(messages, packed));
    messages.push_back(I2cMessage::write(0x10, byte));
    auto status = packI2cMessages(messages, packed);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::invalid_argument);
    CHECK(status.error().message() == "43 messages exceed the i2c-dev limit of 42 per transfer");
}

TEST_CASE("a message longer than i2c-dev's 8192 bytes is refused", "[hal_linux][i2c]")
{
    std::vector<std::uint8_t> big(8193);
    std::array messages{I2cMessage::write(0x50, big)};
    std::vector<i2c_msg> packed;
    auto status = packI2cMessages(messages, packed);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::invalid_argument);
    big.resize(8192);
    messages[0] = I2cMessage::write(0x50, big);
    REQUIRE(packI2cMessages(messages, packed));
    CHECK(packed[0].len == 8192);
}

TEST_CASE("I2C_RDWR errno values map to the HAL's bus errors", "[hal_linux][i2c]")
{
    CHECK(i2cErrcFromErrno(ENXIO) == Errc::nack);
    CHECK(i2cErrcFromErrno(EREMOTEIO) == Errc::nack);
    CHECK(i2cErrcFromErrno(ETIMEDOUT) == Errc::timeout);
    CHECK(i2cErrcFromErrno(EAGAIN) == Errc::arbitration_lost);
    CHECK(i2cErrcFromErrno(ENODEV) == Errc::device_gone);
    CHECK(i2cErrcFromErrno(EIO) == Errc::io);
    CHECK(i2cErrcFromErrno(EINVAL) == Errc::io);
}

TEST_CASE("opening a bus that does not exist names the path and the errno text", "[hal_linux][i2c]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto bus = I2cDevBus::open(dir / "i2c-9");
    REQUIRE_FALSE(bus);
    CHECK(bus.error().code() == Errc::not_found);
    CHECK(bus.error().message() == "i2c: open " + dir / "i2c-9" + ": No such file or directory");
}

TEST_CASE("a file that is not an i2c-dev node fails the functionality query", "[hal_linux][i2c]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.createFile("i2c-0", 0);
    auto bus = I2cDevBus::open(dir / "i2c-0");
    REQUIRE_FALSE(bus);
    CHECK(bus.error().code() == Errc::io);
    // ENOTTY from a kernel; qemu-user, which does not forward unknown ioctls,
    // answers ENOSYS. Either way the message names the device and the ioctl.
    const auto& message = bus.error().message();
    CHECK((message == "i2c-0: I2C_FUNCS: Inappropriate ioctl for device" ||
           message == "i2c-0: I2C_FUNCS: Function not implemented"));
}

TEST_CASE("a real i2c-dev bus opens and supports plain I2C transfers", "[hal_linux][i2c][hw]")
{
    const char* path = "/dev/i2c-0";
    if (!std::filesystem::exists(path)) {
        WARN("no " << path << " on this machine; skipped");
        return;
    }
    auto bus = I2cDevBus::open(path);
    REQUIRE(bus);
    CHECK(((*bus)->functionality() & I2C_FUNC_I2C) != 0);
    CHECK((*bus)->name() == "i2c-0");
}
