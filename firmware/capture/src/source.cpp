// Pixel formats of capture sources.
#include "camhead/capture/source.hpp"

#include <linux/videodev2.h>

namespace camhead::capture {

std::string_view pixelFormatName(PixelFormat format)
{
    switch (format) {
    case PixelFormat::srggb10: return "SRGGB10";
    case PixelFormat::yuyv: return "YUYV";
    case PixelFormat::nv12: return "NV12";
    case PixelFormat::rgb888: return "RGB888";
    }
    return "?";
}

std::uint32_t pixelFormatFourcc(PixelFormat format)
{
    switch (format) {
    case PixelFormat::srggb10: return V4L2_PIX_FMT_SRGGB10;
    case PixelFormat::yuyv: return V4L2_PIX_FMT_YUYV;
    case PixelFormat::nv12: return V4L2_PIX_FMT_NV12;
    case PixelFormat::rgb888: return V4L2_PIX_FMT_RGB24;
    }
    return 0;
}

std::size_t minimumStride(PixelFormat format, int width)
{
    const auto w = std::size_t(width);
    switch (format) {
    case PixelFormat::srggb10: return 2 * w;
    case PixelFormat::yuyv: return 2 * w;
    case PixelFormat::nv12: return w;
    case PixelFormat::rgb888: return 3 * w;
    }
    return 0;
}

std::size_t frameBytes(PixelFormat format, int stride, int height)
{
    const auto bytes = std::size_t(stride) * std::size_t(height);
    return format == PixelFormat::nv12 ? bytes + bytes / 2 : bytes;
}

} // namespace camhead::capture
