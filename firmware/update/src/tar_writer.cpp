// Writes a POSIX ustar archive of regular files into memory (deterministic: mtime 0, uid 0).
#include "camhead/update/tar_writer.hpp"

#include <cstdio>
#include <cstring>

namespace camhead::update {

namespace {

constexpr std::size_t block = 512;

void putOctal(char* field, std::size_t width, std::uint64_t value)
{
    // width-1 octal digits and a NUL
    std::snprintf(field, width, "%0*llo", static_cast<int>(width - 1),
                  static_cast<unsigned long long>(value));
}

} // namespace

namespace {

// The 11 octal digits of a ustar size field (a no-op check on 32-bit hosts).
bool exceedsTarSize(std::uint64_t bytes) { return bytes > 077777777777ull; }

} // namespace

Status TarWriter::add(std::string_view name, std::string_view data, unsigned mode)
{
    if (name.empty() || name.size() > 99)
        return fail(Errc::invalid_argument, "tar: name \"" + std::string(name) +
                                                "\" must have 1 to 99 characters");
    if (exceedsTarSize(data.size()))
        return fail(Errc::invalid_argument, "tar: " + std::string(name) + " is larger than 8 GiB");
    char header[block] = {};
    std::memcpy(header, name.data(), name.size());
    putOctal(header + 100, 8, mode & 07777u);
    putOctal(header + 108, 8, 0);
    putOctal(header + 116, 8, 0);
    putOctal(header + 124, 12, data.size());
    putOctal(header + 136, 12, 0);
    header[156] = '0';
    std::memcpy(header + 257, "ustar", 6);
    std::memcpy(header + 263, "00", 2);
    std::memset(header + 148, ' ', 8);
    unsigned sum = 0;
    for (char c : header)
        sum += static_cast<unsigned char>(c);
    std::snprintf(header + 148, 8, "%06o", sum);
    header[155] = ' ';
    out_.append(header, block);
    out_.append(data);
    out_.append((block - data.size() % block) % block, '\0');
    return ok();
}

std::string TarWriter::finish()
{
    out_.append(2 * block, '\0');
    return std::move(out_);
}

} // namespace camhead::update
