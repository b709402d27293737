// UIO: discovery by name in a fake sysfs tree, map0 as a window, the interrupt protocol.
#include "camhead/hal/linux/uio_device.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>
#include <sys/socket.h>
#include <unistd.h>

using namespace camhead;
using namespace camhead::hal::linux;
using camhead::test::TempDir;
using namespace std::chrono_literals;

namespace {

// <dir>/sys/uioN with a name and map0, and <dir>/dev/uioN as a plain file.
void addUio(const TempDir& dir, unsigned index, const std::string& name, const std::string& addr,
            const std::string& size, const std::string& offset)
{
    const std::string device = "uio" + std::to_string(index);
    dir.write("sys/" + device + "/name", name + "\n");
    dir.write("sys/" + device + "/maps/map0/addr", addr + "\n");
    dir.write("sys/" + device + "/maps/map0/size", size + "\n");
    dir.write("sys/" + device + "/maps/map0/offset", offset + "\n");
    dir.createFile("dev/" + device, 0x2000);
}

UioPaths pathsIn(const TempDir& dir) { return {dir / "sys", dir / "dev"}; }

// Two connected sockets: one end plays /dev/uioN, the test drives the other.
struct FakeUioFd {
    UniqueFd device;
    UniqueFd kernel;
};

FakeUioFd makeSocketPair()
{
    int fds[2] = {-1, -1};
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0)
        return {};
    return {UniqueFd(fds[0]), UniqueFd(fds[1])};
}

} // namespace

TEST_CASE("a UIO device is found by its name attribute", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 0, "stitcher", "0x43c00000", "0x10000", "0x0");
    addUio(dir, 3, "camrx0", "0x43c10000", "0x1000", "0x0");
    dir.write("sys/power/name", "camrx0\n"); // not a uioN entry: ignored

    auto info = UioDevice::find("camrx0", pathsIn(dir));
    REQUIRE(info);
    CHECK(info->index == 3);
    CHECK(info->name == "camrx0");
    CHECK(info->devicePath == dir / "dev/uio3");
    REQUIRE(info->map0);
    CHECK(info->map0->address == 0x43c1'0000);
    CHECK(info->map0->size == 0x1000);
    CHECK(info->map0->offset == 0);
}

TEST_CASE("a UIO name no device has is not found and the error names it", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 0, "stitcher", "0x43c00000", "0x10000", "0x0");
    auto info = UioDevice::find("camrx7", pathsIn(dir));
    REQUIRE_FALSE(info);
    CHECK(info.error().code() == Errc::not_found);
    CHECK(info.error().message() == "uio: no device named 'camrx7' under " + dir / "sys");
}

TEST_CASE("a malformed UIO map size is a parse error naming the attribute", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 1, "camrx0", "0x43c10000", "0x10g00", "0x0");
    auto info = UioDevice::find("camrx0", pathsIn(dir));
    REQUIRE_FALSE(info);
    CHECK(info.error().code() == Errc::parse);
    CHECK(info.error().message() ==
          "uio: " + dir / "sys/uio1/maps/map0/size" + ": '0x10g00' is not a number");
}

TEST_CASE("two UIO devices with the same name are refused rather than guessed", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 2, "camrx", "0x43c10000", "0x1000", "0x0");
    addUio(dir, 5, "camrx", "0x43c20000", "0x1000", "0x0");
    auto info = UioDevice::find("camrx", pathsIn(dir));
    REQUIRE_FALSE(info);
    CHECK(info.error().code() == Errc::invalid_argument);
    CHECK(info.error().message().find("(uio2, uio5)") != std::string::npos);
}

TEST_CASE("a missing UIO class directory is not found", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto info = UioDevice::find("camrx0", pathsIn(dir));
    REQUIRE_FALSE(info);
    CHECK(info.error().code() == Errc::not_found);
}

TEST_CASE("an interrupt-only UIO device has no window", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.write("sys/uio0/name", "frame-irq\n");
    dir.createFile("dev/uio0", 0);
    auto device = UioDevice::open("frame-irq", pathsIn(dir));
    REQUIRE(device);
    CHECK_FALSE((*device)->info().map0);
    auto window = (*device)->mapWindow();
    REQUIRE_FALSE(window);
    CHECK(window.error().code() == Errc::not_found);
}

TEST_CASE("a missing UIO device file is reported with the errno text", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 3, "camrx0", "0x43c10000", "0x1000", "0x0");
    std::filesystem::remove(dir / "dev/uio3");
    auto device = UioDevice::open("camrx0", pathsIn(dir));
    REQUIRE_FALSE(device);
    CHECK(device.error().code() == Errc::not_found);
    CHECK(device.error().message() ==
          "uio: open " + dir / "dev/uio3" + ": No such file or directory");
}

TEST_CASE("the UIO window starts at map0's offset within the page", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    // As uio_pdrv_genirq reports a region at 0x43c10100: page-aligned addr,
    // offset into the page, size covering offset + registers rounded to pages.
    addUio(dir, 0, "camrx0", "0x43c10000", "0x1000", "0x100");
    auto device = UioDevice::open("camrx0", pathsIn(dir));
    REQUIRE(device);
    auto window = (*device)->mapWindow();
    REQUIRE(window);
    CHECK((*window)->name() == "camrx0");
    CHECK((*window)->physBase() == 0x43c1'0100);
    CHECK((*window)->size() == 0xf00);
    REQUIRE((*window)->write32(0x0, 0x0000'0001));
    REQUIRE((*window)->write32(0xefc, 0x8000'0000));
    CHECK(camhead::test::readFileU32(dir / "dev/uio0", 0x100) == 0x0000'0001);
    CHECK(camhead::test::readFileU32(dir / "dev/uio0", 0xffc) == 0x8000'0000);
    CHECK_FALSE((*window)->read32(0xf00));
}

TEST_CASE("enabling a UIO interrupt writes an int32 1 to the device", "[hal_linux][uio]")
{
    auto fds = makeSocketPair();
    REQUIRE(fds.device.valid());
    UioEvent event("camrx0", std::move(fds.device));
    REQUIRE(event.enable());
    std::int32_t written = 0;
    REQUIRE(::read(fds.kernel.get(), &written, sizeof written) == sizeof written);
    CHECK(written == 1);
}

TEST_CASE("waiting on a UIO interrupt returns the kernel's event count", "[hal_linux][uio]")
{
    auto fds = makeSocketPair();
    REQUIRE(fds.device.valid());
    UioEvent event("camrx0", std::move(fds.device));
    const std::uint32_t count = 17;
    REQUIRE(::write(fds.kernel.get(), &count, sizeof count) == sizeof count);
    auto seen = event.wait(1s);
    REQUIRE(seen);
    CHECK(*seen == 17);
}

TEST_CASE("a UIO wait without an interrupt times out", "[hal_linux][uio]")
{
    auto fds = makeSocketPair();
    REQUIRE(fds.device.valid());
    UioEvent event("camrx0", std::move(fds.device));
    auto seen = event.wait(1ms);
    REQUIRE_FALSE(seen);
    CHECK(seen.error().code() == Errc::timeout);
}

TEST_CASE("a UIO wait on a closed device reports the device gone", "[hal_linux][uio]")
{
    auto fds = makeSocketPair();
    REQUIRE(fds.device.valid());
    UioEvent event("camrx0", std::move(fds.device));
    fds.kernel.reset();
    auto seen = event.wait(1s);
    REQUIRE_FALSE(seen);
    CHECK(seen.error().code() == Errc::device_gone);
}

TEST_CASE("a UIO device's event unmasks through the device file", "[hal_linux][uio]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUio(dir, 0, "camrx0", "0x43c10000", "0x1000", "0x0");
    auto device = UioDevice::open("camrx0", pathsIn(dir));
    REQUIRE(device);
    auto event = (*device)->openEvent();
    REQUIRE(event);
    CHECK((*event)->name() == "camrx0");
    CHECK((*event)->fd() >= 0);
    // On the plain file standing in for the device, the unmask write lands at offset 0.
    REQUIRE((*event)->enable());
    CHECK(camhead::test::readFileU32(dir / "dev/uio0", 0) == 1);
}
