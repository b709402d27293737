// Small sysfs text attributes: read trimmed, parse numbers, write in one go.
#include "sysfs.hpp"

#include "camhead/hal/linux/unique_fd.hpp"
#include "os_error.hpp"

#include <cerrno>
#include <charconv>
#include <fcntl.h>
#include <unistd.h>

namespace camhead::hal::linux::sysfs {

namespace {

bool isSpace(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view text)
{
    while (!text.empty() && isSpace(text.front()))
        text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back()))
        text.remove_suffix(1);
    return text;
}

} // namespace

Result<std::string> readTrimmed(const std::string& path)
{
    auto fd = UniqueFd::open(path, O_RDONLY | O_CLOEXEC, "sysfs");
    if (!fd)
        return fail(fd.error());
    std::string text;
    char chunk[256];
    for (;;) {
        const ssize_t n = ::read(fd->get(), chunk, sizeof chunk);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return fail(osError("sysfs: read " + path, errno));
        }
        if (n == 0)
            break;
        text.append(chunk, static_cast<std::size_t>(n));
    }
    return std::string(trim(text));
}

Result<std::uint64_t> parseU64(std::string_view text)
{
    text = trim(text);
    int base = 10;
    if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
        base = 16;
        text.remove_prefix(2);
    }
    std::uint64_t value = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value, base);
    if (text.empty() || ec != std::errc() || ptr != end)
        return fail(Errc::parse, "'" + std::string(text) + "' is not a " +
                                     (base == 16 ? "hex" : "decimal") + " number");
    return value;
}

Result<std::uint64_t> readU64(const std::string& path)
{
    auto text = readTrimmed(path);
    if (!text)
        return fail(text.error());
    auto value = parseU64(*text);
    if (!value)
        return fail(Errc::parse, path + ": '" + *text + "' is not a number");
    return value;
}

Status writeText(const std::string& path, std::string_view text)
{
    // O_TRUNC is what `echo value > attr` does; sysfs ignores it, a fake
    // tree in a test gets exactly the value.
    auto fd = UniqueFd::open(path, O_WRONLY | O_TRUNC | O_CLOEXEC, "sysfs");
    if (!fd)
        return fail(fd.error());
    ssize_t n = 0;
    do
        n = ::write(fd->get(), text.data(), text.size());
    while (n < 0 && errno == EINTR);
    if (n < 0)
        return fail(osError("sysfs: write '" + std::string(text) + "' to " + path, errno));
    if (static_cast<std::size_t>(n) != text.size())
        return fail(Errc::io, "sysfs: short write to " + path + " (" + std::to_string(n) + " of " +
                                  std::to_string(text.size()) + " bytes)");
    return ok();
}

} // namespace camhead::hal::linux::sysfs
