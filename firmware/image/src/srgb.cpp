// The sRGB transfer curve and 8-bit encoding.
#include "camhead/image/image.hpp"

#include <algorithm>
#include <cmath>

namespace camhead::image {

float srgbToLinear(float encoded)
{
    return encoded <= 0.04045f ? encoded / 12.92f
                               : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

float linearToSrgb(float linear)
{
    return linear <= 0.0031308f ? linear * 12.92f
                                : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

Image8 encodeSrgb8(const ImageF& linear)
{
    Image8 out{linear.width, linear.height, linear.channels, {}};
    out.samples.resize(linear.samples.size());
    std::transform(linear.samples.begin(), linear.samples.end(), out.samples.begin(),
                   [](float v) {
                       const float e = linearToSrgb(std::clamp(v, 0.0f, 1.0f));
                       return static_cast<std::uint8_t>(std::lround(e * 255.0f));
                   });
    return out;
}

} // namespace camhead::image
