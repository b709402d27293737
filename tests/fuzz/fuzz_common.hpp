// Helpers shared by the libFuzzer targets: the input as text, as a byte span, or as a file.
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

namespace camhead::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size)
{
    return std::string(reinterpret_cast<const char*>(data), size);
}

inline std::span<const std::uint8_t> bytes(const std::uint8_t* data, std::size_t size) { return {data, size}; }

// The input as an anonymous in-memory file (memfd), for parsers that only take a
// path: path() is /proc/self/fd/N, valid until the object goes.
class MemFile {
public:
    MemFile(const std::uint8_t* data, std::size_t size)
    {
        fd_ = memfd_create("fuzz-input", MFD_CLOEXEC);
        if (fd_ < 0)
            std::abort();
        std::size_t done = 0;
        while (done < size) {
            const ssize_t n = ::write(fd_, data + done, size - done);
            if (n <= 0)
                std::abort();
            done += static_cast<std::size_t>(n);
        }
        path_ = "/proc/self/fd/" + std::to_string(fd_);
    }
    ~MemFile() { ::close(fd_); }
    MemFile(const MemFile&) = delete;
    MemFile& operator=(const MemFile&) = delete;

    const std::string& path() const { return path_; }

private:
    int fd_ = -1;
    std::string path_;
};

} // namespace camhead::fuzz
