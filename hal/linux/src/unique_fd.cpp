// An owned file descriptor.
#include "camhead/hal/linux/unique_fd.hpp"

#include "os_error.hpp"

#include <cerrno>
#include <fcntl.h>
#include <unistd.h>

namespace camhead::hal::linux {

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept
{
    if (this != &other)
        reset(other.release());
    return *this;
}

Result<UniqueFd> UniqueFd::open(const std::string& path, int flags, std::string_view who)
{
    int fd = -1;
    do
        fd = ::open(path.c_str(), flags);
    while (fd < 0 && errno == EINTR);
    if (fd < 0)
        return fail(osError(std::string(who) + ": open " + path, errno));
    return UniqueFd(fd);
}

int UniqueFd::release()
{
    const int fd = fd_;
    fd_ = -1;
    return fd;
}

void UniqueFd::reset(int fd)
{
    // close(2) must not be retried on EINTR on Linux: the fd is gone either way.
    if (fd_ >= 0)
        ::close(fd_);
    fd_ = fd;
}

Result<UniqueFd> UniqueFd::duplicate(std::string_view who) const
{
    const int fd = ::fcntl(fd_, F_DUPFD_CLOEXEC, 0);
    if (fd < 0)
        return fail(osError(std::string(who) + ": dup", errno));
    return UniqueFd(fd);
}

} // namespace camhead::hal::linux
