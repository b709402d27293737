// u-dma-buf: sysfs parsing, first-fit sub-allocation and sync writes against a fake tree.
#include "camhead/hal/linux/udmabuf_allocator.hpp"
#include "temp_dir.hpp"

#include <algorithm>
#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::linux;
using camhead::test::readFile;
using camhead::test::TempDir;

namespace {

constexpr std::uint64_t physBase = 0x3f00'0000;
constexpr std::size_t bufferSize = 64 * 1024;

// <dir>/sys/<name>/ as u-dma-buf prints it, <dir>/dev/<name> as a plain file.
void addUdmabuf(const TempDir& dir, const std::string& name, const std::string& physAddr,
                const std::string& size, std::uint64_t fileSize)
{
    dir.write("sys/" + name + "/phys_addr", physAddr + "\n");
    dir.write("sys/" + name + "/size", size + "\n");
    for (const char* attribute :
         {"sync_offset", "sync_size", "sync_direction", "sync_for_cpu", "sync_for_device"})
        dir.write("sys/" + name + "/" + attribute, "0\n");
    dir.createFile("dev/" + name, fileSize);
}

UdmabufOptions optionsIn(const TempDir& dir)
{
    UdmabufOptions options;
    options.sysfsRoot = dir / "sys";
    options.devRoot = dir / "dev";
    return options;
}

std::unique_ptr<UdmabufAllocator> openFake(const TempDir& dir)
{
    addUdmabuf(dir, "udmabuf0", "0x000000003f000000", std::to_string(bufferSize), bufferSize);
    auto allocator = UdmabufAllocator::open("udmabuf0", optionsIn(dir));
    return allocator ? std::move(*allocator) : nullptr;
}

} // namespace

TEST_CASE("a u-dma-buf's physical address and size come from sysfs", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    CHECK(allocator->bufferName() == "udmabuf0");
    CHECK(allocator->physAddress() == physBase);
    CHECK(allocator->capacity() == bufferSize);
    CHECK(allocator->bytesFree() == bufferSize);
}

TEST_CASE("a malformed u-dma-buf phys_addr is a parse error naming the file",
          "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUdmabuf(dir, "udmabuf0", "0x3f00zz00", "65536", bufferSize);
    auto allocator = UdmabufAllocator::open("udmabuf0", optionsIn(dir));
    REQUIRE_FALSE(allocator);
    CHECK(allocator.error().code() == Errc::parse);
    CHECK(allocator.error().message() ==
          "udmabuf: " + dir / "sys/udmabuf0/phys_addr" + ": '0x3f00zz00' is not a number");
}

TEST_CASE("a u-dma-buf that does not exist is not found", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = UdmabufAllocator::open("udmabuf9", optionsIn(dir));
    REQUIRE_FALSE(allocator);
    CHECK(allocator.error().code() == Errc::not_found);
}

TEST_CASE("sub-allocations are first-fit and 4096-aligned in bus and CPU address",
          "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);

    auto a = allocator->allocate(100, "a");
    auto b = allocator->allocate(5000, "b");
    auto c = allocator->allocate(4096, "c");
    REQUIRE(a);
    REQUIRE(b);
    REQUIRE(c);
    CHECK((*a)->busAddress() == physBase);
    CHECK((*b)->busAddress() == physBase + 0x1000);
    CHECK((*c)->busAddress() == physBase + 0x3000);
    CHECK((*a)->size() == 100);
    CHECK((*b)->size() == 5000);
    CHECK((*b)->cpu() - (*a)->cpu() == 0x1000);
    CHECK(allocator->bytesFree() == bufferSize - 0x4000);

    b->reset(); // frees 0x1000..0x3000
    auto d = allocator->allocate(4096, "d");
    REQUIRE(d);
    CHECK((*d)->busAddress() == physBase + 0x1000);
    auto e = allocator->allocate(8192, "e"); // 0x2000 is free but only 4096 long
    REQUIRE(e);
    CHECK((*e)->busAddress() == physBase + 0x4000);
}

TEST_CASE("an allocation larger than any free range is out of memory", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto first = allocator->allocate(bufferSize - 4096, "frames");
    REQUIRE(first);
    auto second = allocator->allocate(4097, "lut");
    REQUIRE_FALSE(second);
    CHECK(second.error().code() == Errc::no_memory);
    auto zero = allocator->allocate(0, "empty");
    REQUIRE_FALSE(zero);
    CHECK(zero.error().code() == Errc::invalid_argument);
}

TEST_CASE("CPU writes to a sub-allocation land in the u-dma-buf at its offset",
          "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto skip = allocator->allocate(4096, "skip");
    auto frame = allocator->allocate(256, "frame");
    REQUIRE(skip);
    REQUIRE(frame);
    auto bytes = (*frame)->bytes();
    std::fill(bytes.begin(), bytes.end(), std::uint8_t{0x5a});
    const std::string contents = readFile(dir / "dev/udmabuf0");
    REQUIRE(contents.size() == bufferSize);
    CHECK(contents[4095] == '\0');
    CHECK(contents[4096] == '\x5a');
    CHECK(contents[4096 + 255] == '\x5a');
    CHECK(contents[4096 + 256] == '\0');
}

TEST_CASE("sync for device writes offset, size, direction 1, then sync_for_device",
          "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto skip = allocator->allocate(8192, "skip");
    auto lut = allocator->allocate(4096, "lut");
    REQUIRE(skip);
    REQUIRE(lut);
    REQUIRE((*lut)->syncForDevice(16, 1024));
    CHECK(readFile(dir / "sys/udmabuf0/sync_offset") == "8208");
    CHECK(readFile(dir / "sys/udmabuf0/sync_size") == "1024");
    CHECK(readFile(dir / "sys/udmabuf0/sync_direction") == "1");
    CHECK(readFile(dir / "sys/udmabuf0/sync_for_device") == "1");
    CHECK(readFile(dir / "sys/udmabuf0/sync_for_cpu") == "0\n");
}

TEST_CASE("sync for CPU writes direction 2, then sync_for_cpu", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto frame = allocator->allocate(4096, "frame");
    REQUIRE(frame);
    REQUIRE((*frame)->syncForCpu(0, 4096));
    CHECK(readFile(dir / "sys/udmabuf0/sync_offset") == "0");
    CHECK(readFile(dir / "sys/udmabuf0/sync_size") == "4096");
    CHECK(readFile(dir / "sys/udmabuf0/sync_direction") == "2");
    CHECK(readFile(dir / "sys/udmabuf0/sync_for_cpu") == "1");
    CHECK(readFile(dir / "sys/udmabuf0/sync_for_device") == "0\n");
}

TEST_CASE("a sync past the end of a sub-allocation never reaches sysfs", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto frame = allocator->allocate(100, "frame");
    REQUIRE(frame);
    // The reservation is 4096 bytes, but the buffer is 100: byte 100 is not its own.
    auto status = (*frame)->syncForDevice(0, 101);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::out_of_window);
    CHECK(readFile(dir / "sys/udmabuf0/sync_for_device") == "0\n");
}

TEST_CASE("a failing sync attribute is reported with the buffer's name", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto frame = allocator->allocate(4096, "frame");
    REQUIRE(frame);
    std::filesystem::remove(dir / "sys/udmabuf0/sync_for_cpu");
    auto status = (*frame)->syncForCpu(0, 16);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::not_found);
    CHECK(status.error().message().starts_with("frame: udmabuf0: sysfs: open "));
}

TEST_CASE("a sub-allocation stays usable after its allocator is gone", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto allocator = openFake(dir);
    REQUIRE(allocator);
    auto frame = allocator->allocate(4096, "frame");
    REQUIRE(frame);
    allocator.reset();
    (*frame)->bytes()[0] = 0x77;
    CHECK(readFile(dir / "dev/udmabuf0")[0] == '\x77');
    CHECK((*frame)->syncForDevice(0, 1));
}

TEST_CASE("an uncached u-dma-buf maps the same buffer", "[hal_linux][udmabuf]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    addUdmabuf(dir, "udmabuf1", "0x3f100000", "8192", 8192);
    UdmabufOptions options = optionsIn(dir);
    options.cached = false;
    auto allocator = UdmabufAllocator::open("udmabuf1", options);
    REQUIRE(allocator);
    auto frame = (*allocator)->allocate(8192, "frame");
    REQUIRE(frame);
    CHECK((*frame)->busAddress() == 0x3f10'0000);
    (*frame)->bytes()[8191] = 0x42;
    CHECK(readFile(dir / "dev/udmabuf1")[8191] == '\x42');
}
