// The sysfs helper reads attributes as the kernel prints them and writes them in one go.
#include "sysfs.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::linux;
using camhead::test::TempDir;

TEST_CASE("numbers with a 0x prefix parse as hex and others as decimal", "[hal_linux][sysfs]")
{
    CHECK(sysfs::parseU64("0x000000001f000000") == 0x1f00'0000u);
    CHECK(sysfs::parseU64("0X1F") == 0x1fu);
    CHECK(sysfs::parseU64("4096") == 4096u);
    CHECK(sysfs::parseU64(" 0x10\n") == 0x10u);
    CHECK(sysfs::parseU64("0") == 0u);
}

TEST_CASE("text that is not a whole number is a parse error", "[hal_linux][sysfs]")
{
    for (const char* text : {"", "0x", "12abc", "-1", "0xzz", "1 2"}) {
        auto value = sysfs::parseU64(text);
        REQUIRE_FALSE(value);
        CHECK(value.error().code() == Errc::parse);
    }
}

TEST_CASE("an attribute reads back without its trailing newline", "[hal_linux][sysfs]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.write("name", "  camrx0\n");
    CHECK(sysfs::readTrimmed(dir / "name") == std::string("camrx0"));
}

TEST_CASE("a malformed numeric attribute names the file and the text", "[hal_linux][sysfs]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.write("size", "lots\n");
    auto value = sysfs::readU64(dir / "size");
    REQUIRE_FALSE(value);
    CHECK(value.error().code() == Errc::parse);
    CHECK(value.error().message() == dir / "size" + ": 'lots' is not a number");
}

TEST_CASE("a missing attribute is not found and carries the errno text", "[hal_linux][sysfs]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto text = sysfs::readTrimmed(dir / "absent");
    REQUIRE_FALSE(text);
    CHECK(text.error().code() == Errc::not_found);
    CHECK(text.error().message() ==
          "sysfs: open " + dir / "absent" + ": No such file or directory");
}

TEST_CASE("writing replaces the attribute's contents and never creates one", "[hal_linux][sysfs]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.write("sync_size", "123456\n");
    REQUIRE(sysfs::writeText(dir / "sync_size", "42"));
    CHECK(camhead::test::readFile(dir / "sync_size") == "42");

    auto status = sysfs::writeText(dir / "no_such_attribute", "1");
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::not_found);
    CHECK_FALSE(std::filesystem::exists(dir / "no_such_attribute"));
}
