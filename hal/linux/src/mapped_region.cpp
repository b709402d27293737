// A shared mmap of a file range, page-aligned around an arbitrary offset.
#include "camhead/hal/linux/mapped_region.hpp"

#include "os_error.hpp"

#include <cerrno>
#include <limits>
#include <string>
#include <sys/mman.h>
#include <sys/types.h>
#include <unistd.h>
#include <utility>

static_assert(sizeof(off_t) >= 8,
              "build with _FILE_OFFSET_BITS=64 so offsets above 2 GiB can be mapped");

namespace camhead::hal::linux {

namespace {

// MAP_FAILED is ((void *) -1), an old-style cast.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
bool mmapFailed(const void* address) { return address == MAP_FAILED; }
#pragma GCC diagnostic pop

} // namespace

MappedRegion::MappedRegion(void* base, std::size_t mappedLength, std::size_t pageOffset,
                           std::size_t size)
    : base_(base), mappedLength_(mappedLength),
      data_(static_cast<std::uint8_t*>(base) + pageOffset), size_(size)
{
}

MappedRegion::MappedRegion(MappedRegion&& other) noexcept
    : base_(std::exchange(other.base_, nullptr)),
      mappedLength_(std::exchange(other.mappedLength_, 0)),
      data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0))
{
}

MappedRegion& MappedRegion::operator=(MappedRegion&& other) noexcept
{
    if (this != &other) {
        reset();
        base_ = std::exchange(other.base_, nullptr);
        mappedLength_ = std::exchange(other.mappedLength_, 0);
        data_ = std::exchange(other.data_, nullptr);
        size_ = std::exchange(other.size_, 0);
    }
    return *this;
}

void MappedRegion::reset()
{
    if (base_ != nullptr)
        ::munmap(base_, mappedLength_);
    base_ = nullptr;
    mappedLength_ = 0;
    data_ = nullptr;
    size_ = 0;
}

std::size_t MappedRegion::pageSize()
{
    static const std::size_t bytes = [] {
        const long value = ::sysconf(_SC_PAGESIZE);
        return value > 0 ? static_cast<std::size_t>(value) : std::size_t{4096};
    }();
    return bytes;
}

Result<MappedRegion> MappedRegion::map(int fd, std::uint64_t fileOffset, std::size_t length,
                                       std::string_view who)
{
    const std::string where =
        std::string(who) + ": mmap " + hex(length) + " bytes at " + hex(fileOffset);
    if (length == 0)
        return fail(Errc::invalid_argument, where + ": empty region");

    const std::uint64_t page = pageSize();
    const std::uint64_t alignedOffset = fileOffset & ~(page - 1);
    const std::uint64_t pageOffset = fileOffset - alignedOffset;
    const std::uint64_t maxLength = std::numeric_limits<std::size_t>::max() - page;
    if (length > maxLength - pageOffset ||
        alignedOffset > static_cast<std::uint64_t>(std::numeric_limits<off_t>::max()))
        return fail(Errc::invalid_argument, where + ": does not fit the address space");
    const std::size_t mappedLength =
        static_cast<std::size_t>((pageOffset + length + page - 1) & ~(page - 1));

    void* base = ::mmap(nullptr, mappedLength, PROT_READ | PROT_WRITE, MAP_SHARED, fd,
                        static_cast<off_t>(alignedOffset));
    if (mmapFailed(base))
        return fail(osError(Errc::io, where, errno));
    return MappedRegion(base, mappedLength, static_cast<std::size_t>(pageOffset), length);
}

} // namespace camhead::hal::linux
