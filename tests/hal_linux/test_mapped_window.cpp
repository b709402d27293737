// mmap'ed windows: accesses hit the right bytes of the file behind them.
#include "camhead/hal/linux/dev_mem_window.hpp"
#include "camhead/hal/linux/mapped_window.hpp"
#include "camhead/hal/linux/unique_fd.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>
#include <sys/mman.h>
#include <unistd.h>

using namespace camhead;
using namespace camhead::hal::linux;
using camhead::test::TempDir;

namespace {

// An anonymous memory file of `size` zero bytes.
UniqueFd makeMemfd(std::size_t size)
{
    UniqueFd fd(::memfd_create("camhead-test", MFD_CLOEXEC));
    if (fd.valid() && ::ftruncate(fd.get(), static_cast<off_t>(size)) != 0)
        fd.reset();
    return fd;
}

std::uint32_t preadU32(int fd, std::uint64_t offset)
{
    std::uint32_t value = 0xeeee'eeee;
    if (::pread(fd, &value, sizeof value, static_cast<off_t>(offset)) != sizeof value)
        return 0xeeee'eeee;
    return value;
}

} // namespace

TEST_CASE("window writes land in the file at the region offset plus the register offset",
          "[hal_linux][mmio]")
{
    const std::size_t page = MappedRegion::pageSize();
    UniqueFd fd = makeMemfd(2 * page);
    REQUIRE(fd.valid());
    // A region starting 0x10 bytes into the second page: not page-aligned.
    auto region = MappedRegion::map(fd.get(), page + 0x10, 0x40, "test");
    REQUIRE(region);
    auto window = MappedWindow::create("memfd", std::move(*region), 0x43c0'0010);
    REQUIRE(window);
    CHECK((*window)->size() == 0x40);
    CHECK((*window)->physBase() == 0x43c0'0010);

    REQUIRE((*window)->write32(0x0, 0x1234'5678));
    REQUIRE((*window)->write32(0x3c, 0xdead'beef));
    CHECK(preadU32(fd.get(), page + 0x10) == 0x1234'5678);
    CHECK(preadU32(fd.get(), page + 0x10 + 0x3c) == 0xdead'beef);
    CHECK(preadU32(fd.get(), page + 0x0c) == 0);
    CHECK(preadU32(fd.get(), page + 0x50) == 0);
}

TEST_CASE("window reads see what was written to the file", "[hal_linux][mmio]")
{
    UniqueFd fd = makeMemfd(MappedRegion::pageSize());
    REQUIRE(fd.valid());
    const std::uint32_t value = 0xa5a5'0f0f;
    REQUIRE(::pwrite(fd.get(), &value, sizeof value, 0x20) == sizeof value);
    auto region = MappedRegion::map(fd.get(), 0, 0x100, "test");
    REQUIRE(region);
    auto window = MappedWindow::create("memfd", std::move(*region), 0);
    REQUIRE(window);
    CHECK((*window)->read32(0x20) == value);
    REQUIRE((*window)->update32(0x20, 0x0000'ff00, 0x0000'1200));
    CHECK(preadU32(fd.get(), 0x20) == 0xa5a5'120f);
}

TEST_CASE("window accesses outside the region or unaligned are refused", "[hal_linux][mmio]")
{
    UniqueFd fd = makeMemfd(MappedRegion::pageSize());
    REQUIRE(fd.valid());
    auto region = MappedRegion::map(fd.get(), 0, 0x40, "test");
    REQUIRE(region);
    auto window = MappedWindow::create("memfd", std::move(*region), 0);
    REQUIRE(window);

    auto past = (*window)->write32(0x40, 1);
    REQUIRE_FALSE(past);
    CHECK(past.error().code() == Errc::out_of_window);
    auto unaligned = (*window)->read32(0x6);
    REQUIRE_FALSE(unaligned);
    CHECK(unaligned.error().code() == Errc::unaligned);
    // Nothing reached the file, not even past the window inside the same page.
    CHECK(preadU32(fd.get(), 0x40) == 0);
}

TEST_CASE("a region starting off a 32-bit boundary cannot become a window", "[hal_linux][mmio]")
{
    UniqueFd fd = makeMemfd(MappedRegion::pageSize());
    REQUIRE(fd.valid());
    auto region = MappedRegion::map(fd.get(), 0x2, 0x10, "test");
    REQUIRE(region);
    auto window = MappedWindow::create("memfd", std::move(*region), 0x2);
    REQUIRE_FALSE(window);
    CHECK(window.error().code() == Errc::unaligned);
}

TEST_CASE("an empty region cannot be mapped", "[hal_linux][mmio]")
{
    UniqueFd fd = makeMemfd(MappedRegion::pageSize());
    REQUIRE(fd.valid());
    auto region = MappedRegion::map(fd.get(), 0, 0, "test");
    REQUIRE_FALSE(region);
    CHECK(region.error().code() == Errc::invalid_argument);
}

TEST_CASE("a /dev/mem window at a non-page-aligned address maps the containing pages",
          "[hal_linux][devmem]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    const std::size_t page = MappedRegion::pageSize();
    // The temp file stands in for /dev/mem: file offset == physical address.
    dir.createFile("mem", 3 * page);
    const std::uint64_t phys = page + 0x104;
    auto window = DevMemWindow::open("fake", phys, 0x20, dir / "mem");
    REQUIRE(window);
    CHECK((*window)->physBase() == phys);
    CHECK((*window)->size() == 0x20);
    REQUIRE((*window)->write32(0x0, 0xcafe'f00d));
    REQUIRE((*window)->write32(0x1c, 0x0bad'cafe));
    CHECK(camhead::test::readFileU32(dir / "mem", phys) == 0xcafe'f00d);
    CHECK(camhead::test::readFileU32(dir / "mem", phys + 0x1c) == 0x0bad'cafe);
    CHECK(camhead::test::readFileU32(dir / "mem", phys - 4) == 0);
}

TEST_CASE("a /dev/mem window at an unaligned physical address is refused", "[hal_linux][devmem]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    dir.createFile("mem", MappedRegion::pageSize());
    auto window = DevMemWindow::open("fake", 0x102, 0x10, dir / "mem");
    REQUIRE_FALSE(window);
    CHECK(window.error().code() == Errc::unaligned);
}

TEST_CASE("a missing /dev/mem is not found and says which file", "[hal_linux][devmem]")
{
    TempDir dir;
    REQUIRE(dir.valid());
    auto window = DevMemWindow::open("vdma0", 0x4300'0000, 0x100, dir / "mem");
    REQUIRE_FALSE(window);
    CHECK(window.error().code() == Errc::not_found);
    CHECK(window.error().message() ==
          "vdma0: devmem: open " + dir / "mem" + ": No such file or directory");
}
