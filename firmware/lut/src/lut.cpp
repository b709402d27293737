// Contribution packing and the blend mode names.
#include "camhead/lut/lut.hpp"

namespace camhead::lut {

std::string_view blendModeName(BlendMode mode)
{
    switch (mode) {
    case BlendMode::nearest: return "nearest";
    case BlendMode::feather: return "feather";
    case BlendMode::gaussian: return "gaussian";
    }
    return "?";
}

std::optional<BlendMode> blendModeFromName(std::string_view name)
{
    for (auto mode : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian})
        if (blendModeName(mode) == name)
            return mode;
    return std::nullopt;
}

std::uint64_t Contribution::pack() const
{
    return std::uint64_t(x) | std::uint64_t(y) << 16 | std::uint64_t(camera & 0x3f) << 32 |
           std::uint64_t(rangeTerm ? 1 : 0) << 38 | std::uint64_t(weight & 0x7fff) << 39 |
           std::uint64_t(gain & 0x3ff) << 54;
}

Contribution Contribution::unpack(std::uint64_t word)
{
    Contribution c;
    c.x = static_cast<std::uint16_t>(word & 0xffff);
    c.y = static_cast<std::uint16_t>((word >> 16) & 0xffff);
    c.camera = static_cast<std::uint8_t>((word >> 32) & 0x3f);
    c.rangeTerm = ((word >> 38) & 1) != 0;
    c.weight = static_cast<std::uint16_t>((word >> 39) & 0x7fff);
    c.gain = static_cast<std::uint16_t>((word >> 54) & 0x3ff);
    return c;
}

} // namespace camhead::lut
