// fpga_manager: flags, firmware, then the state must read "operating".
#include "camhead/hal/linux/fpga_manager.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::linux;
using camhead::test::readFile;
using camhead::test::TempDir;

namespace {

// A fake manager whose state is already `state` (a real one changes it while loading).
void addManager(const TempDir& dir, const std::string& state)
{
    dir.write("fpga0/flags", "0\n");
    dir.write("fpga0/firmware", "\n");
    dir.write("fpga0/state", state + "\n");
}

} // namespace

TEST_CASE("loading a bitstream writes flags then the firmware name", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "operating");
    FpgaManager manager(dir / "fpga0");
    REQUIRE(manager.load("camhead/stitcher.bit.bin"));
    CHECK(readFile(dir / "fpga0/flags") == "0");
    CHECK(readFile(dir / "fpga0/firmware") == "camhead/stitcher.bit.bin");
}

TEST_CASE("partial reconfiguration flags are written as hex", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "operating");
    FpgaManager manager(dir / "fpga0");
    REQUIRE(manager.load("rp_lut.bin", FpgaManager::partialReconfiguration | 0x10));
    CHECK(readFile(dir / "fpga0/flags") == "11");
}

TEST_CASE("a state other than operating after loading is refused and reported", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "write error");
    FpgaManager manager(dir / "fpga0");
    auto status = manager.load("stitcher.bin");
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::refused);
    CHECK(status.error().message() ==
          "fpga0: after loading 'stitcher.bin' the state is 'write error', not 'operating'");
}

TEST_CASE("a firmware name must be relative to /lib/firmware", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "operating");
    FpgaManager manager(dir / "fpga0");
    CHECK(manager.load("/lib/firmware/stitcher.bin").error().code() == Errc::invalid_argument);
    CHECK(manager.load("").error().code() == Errc::invalid_argument);
    CHECK(readFile(dir / "fpga0/firmware") == "\n");
}

TEST_CASE("a failed firmware write reports the errno text and the state", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "unknown");
    std::filesystem::remove(dir / "fpga0/firmware");
    FpgaManager manager(dir / "fpga0");
    auto status = manager.load("stitcher.bin");
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::not_found);
    CHECK(status.error().message() == "fpga0: load 'stitcher.bin': sysfs: open " +
                                          dir / "fpga0/firmware" +
                                          ": No such file or directory (state 'unknown')");
}

TEST_CASE("the manager state reads back trimmed", "[hal_linux][fpga]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addManager(dir, "operating");
    CHECK(FpgaManager(dir / "fpga0").state() == std::string("operating"));
}
