// /dev/mem mappings with O_SYNC (uncached on ARM), released on destruction.
#include "phys_mem.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace camhead::diag {

Result<PhysMapping> PhysMapping::map(std::uint64_t address, std::uint64_t length, bool writable)
{
    const int fd = ::open("/dev/mem", (writable ? O_RDWR : O_RDONLY) | O_SYNC | O_CLOEXEC);
    if (fd < 0)
        return fail(Errc::io, std::string("/dev/mem: ") + std::strerror(errno));
    const std::uint64_t page = std::uint64_t(::sysconf(_SC_PAGESIZE));
    const std::uint64_t base = address & ~(page - 1);
    const std::uint64_t size = (address - base + length + page - 1) & ~(page - 1);
    void* p = ::mmap(nullptr, size, PROT_READ | (writable ? PROT_WRITE : 0), MAP_SHARED, fd, off_t(base));
    const int error = errno;
    ::close(fd);
    if (p == MAP_FAILED)
        return fail(Errc::io, "/dev/mem at " + hex(base, 8) + "+" + hex(size) + ": mmap: " + std::strerror(error));
    return PhysMapping(p, size, address - base);
}

PhysMapping::~PhysMapping()
{
    if (base_)
        ::munmap(base_, size_);
}

} // namespace camhead::diag
