// Reads a POSIX ustar archive of regular files, refusing anything else (links, devices, bad sums).
#include "camhead/update/tar_reader.hpp"

#include <cstdint>

namespace camhead::update {

namespace {

constexpr std::size_t block = 512;

bool parseOctal(std::string_view field, std::uint64_t& value)
{
    value = 0;
    std::size_t i = 0;
    while (i < field.size() && field[i] == ' ')
        ++i;
    bool any = false;
    for (; i < field.size() && field[i] >= '0' && field[i] <= '7'; ++i) {
        if (value > (UINT64_MAX >> 3))
            return false;
        value = value << 3 | static_cast<unsigned>(field[i] - '0');
        any = true;
    }
    for (; i < field.size(); ++i)
        if (field[i] != '\0' && field[i] != ' ')
            return false;
    return any;
}

std::string cString(std::string_view field)
{
    const auto nul = field.find('\0');
    return std::string(field.substr(0, nul));
}

} // namespace

Result<std::vector<TarEntry>> TarReader::read(std::string_view archive, const std::string& what)
{
    std::vector<TarEntry> entries;
    std::size_t pos = 0;
    while (true) {
        if (pos + block > archive.size())
            return fail(Errc::parse, what + ": truncated (no end-of-archive blocks)");
        const std::string_view header = archive.substr(pos, block);
        if (header.find_first_not_of('\0') == std::string_view::npos)
            return entries;
        const std::string where = what + ": entry at byte " + std::to_string(pos);
        std::uint64_t sum = 0;
        if (!parseOctal(header.substr(148, 8), sum))
            return fail(Errc::parse, where + ": not a tar header");
        std::uint64_t computed = 0;
        for (std::size_t i = 0; i < block; ++i)
            computed += (i >= 148 && i < 156) ? ' ' : static_cast<unsigned char>(header[i]);
        if (computed != sum)
            return fail(Errc::parse, where + ": header checksum mismatch");
        if (header.substr(257, 5) != "ustar")
            return fail(Errc::parse, where + ": not a ustar header");
        const char type = header[156];
        TarEntry entry;
        entry.name = cString(header.substr(0, 100));
        if (type != '0' && type != '\0')
            return fail(Errc::parse, where + ": " + entry.name + " is not a regular file");
        if (!cString(header.substr(345, 155)).empty())
            return fail(Errc::parse, where + ": long names (ustar prefix) are not used by bundles");
        std::uint64_t mode = 0, size = 0;
        if (!parseOctal(header.substr(100, 8), mode) || !parseOctal(header.substr(124, 12), size))
            return fail(Errc::parse, where + ": bad mode or size field");
        pos += block;
        if (size > archive.size() - pos)
            return fail(Errc::parse, what + ": " + entry.name + " is truncated (" +
                                         std::to_string(size) + " bytes declared, " +
                                         std::to_string(archive.size() - pos) + " left)");
        entry.mode = static_cast<unsigned>(mode & 07777u);
        const auto bytes = static_cast<std::size_t>(size); // <= archive.size(), checked above
        entry.data = std::string(archive.substr(pos, bytes));
        pos += (bytes + block - 1) / block * block;
        entries.push_back(std::move(entry));
    }
}

} // namespace camhead::update
