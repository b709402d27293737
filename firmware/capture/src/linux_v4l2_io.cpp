// V4l2Io on the real system calls.
#include "camhead/capture/v4l2_io.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace camhead::capture {

namespace {

class LinuxV4l2Io final : public V4l2Io {
public:
    Result<int> open(const std::string& path) override
    {
        const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0)
            return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                        path + ": " + std::strerror(errno));
        return fd;
    }

    void close(int fd) override { ::close(fd); }

    int ioctl(int fd, unsigned long request, void* argument) override
    {
        for (;;) {
            if (::ioctl(fd, request, argument) == 0)
                return 0;
            if (errno != EINTR)
                return -errno;
        }
    }

    Result<void*> mmap(int fd, std::size_t length, std::int64_t offset) override
    {
        void* address = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, off_t(offset));
        if (address == MAP_FAILED)
            return fail(Errc::io, std::string("mmap of a capture buffer: ") + std::strerror(errno));
        return address;
    }

    void munmap(void* address, std::size_t length) override { ::munmap(address, length); }

    Result<bool> pollReadable(int fd, hal::Nanos timeout) override
    {
        pollfd p{fd, POLLIN, 0};
        const auto ms = std::max<long long>(0, (timeout.count() + 999'999) / 1'000'000);
        for (;;) {
            const int n = ::poll(&p, 1, int(std::min<long long>(ms, 1 << 30)));
            if (n >= 0) {
                if (n > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN))
                    return fail(Errc::device_gone, "capture device reported an error or hang-up");
                return n > 0;
            }
            if (errno != EINTR)
                return fail(Errc::io, std::string("poll: ") + std::strerror(errno));
        }
    }
};

} // namespace

std::unique_ptr<V4l2Io> makeLinuxV4l2Io() { return std::make_unique<LinuxV4l2Io>(); }

} // namespace camhead::capture
