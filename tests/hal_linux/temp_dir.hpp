// A fresh directory per test (mkdtemp), removed with everything in it afterwards.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>
#include <vector>

namespace camhead::test {

class TempDir {
public:
    TempDir()
    {
        const char* base = std::getenv("TMPDIR");
        std::string pattern = std::string(base != nullptr && *base != '\0' ? base : "/tmp") +
                              "/camhead-hal-linux-XXXXXX";
        std::vector<char> buffer(pattern.begin(), pattern.end());
        buffer.push_back('\0');
        if (::mkdtemp(buffer.data()) != nullptr)
            path_ = buffer.data();
    }
    ~TempDir()
    {
        if (!path_.empty()) {
            std::error_code ec;
            std::filesystem::remove_all(path_, ec);
        }
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    bool valid() const { return !path_.empty(); }
    const std::string& path() const { return path_; }
    std::string operator/(std::string_view relative) const
    {
        return path_ + "/" + std::string(relative);
    }

    // Write `text` to `relative`, creating parent directories.
    void write(std::string_view relative, std::string_view text) const
    {
        const std::filesystem::path file = *this / relative;
        std::filesystem::create_directories(file.parent_path());
        std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    }

    // A zero-filled file of `size` bytes, standing in for a device node.
    void createFile(std::string_view relative, std::uint64_t size) const
    {
        write(relative, "");
        std::filesystem::resize_file(*this / relative, size);
    }

private:
    std::string path_;
};

// The whole file, or "" if it cannot be opened.
inline std::string readFile(const std::string& path)
{
    std::string text;
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return text;
    char chunk[4096];
    ssize_t n = 0;
    while ((n = ::read(fd, chunk, sizeof chunk)) > 0)
        text.append(chunk, static_cast<std::size_t>(n));
    ::close(fd);
    return text;
}

// The native-endian u32 at `offset` of a file, read with pread (not through
// any mapping); 0xeeeeeeee if the file is too short or missing.
inline std::uint32_t readFileU32(const std::string& path, std::uint64_t offset)
{
    std::uint32_t value = 0xeeee'eeee;
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        std::uint32_t read = 0;
        if (::pread(fd, &read, sizeof read, static_cast<off_t>(offset)) == sizeof read)
            value = read;
        ::close(fd);
    }
    return value;
}

// Write a native-endian u32 at `offset` of a file with pwrite.
inline bool writeFileU32(int fd, std::uint64_t offset, std::uint32_t value)
{
    return ::pwrite(fd, &value, sizeof value, static_cast<off_t>(offset)) == sizeof value;
}

} // namespace camhead::test
