// Table-driven CRC-32, slicing one byte at a time.
#include "camhead/hal/crc32.hpp"

#include <array>

namespace camhead {

namespace {

constexpr std::array<std::uint32_t, 256> makeTable()
{
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
        std::uint32_t c = i;
        for (int bit = 0; bit < 8; ++bit)
            c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    return table;
}

constexpr auto table = makeTable();

} // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t previous)
{
    std::uint32_t c = ~previous;
    for (auto byte : bytes)
        c = table[(c ^ byte) & 0xffu] ^ (c >> 8);
    return ~c;
}

} // namespace camhead
