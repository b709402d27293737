// Driver of the framebuffer scan-out (scanout IP): framebuffers, stride, format, flips and underruns.
#pragma once

#include "camhead/hal/mmio.hpp"

#include <array>

namespace camhead::drivers {

enum class ScanoutFormat : std::uint8_t { rgb888 = 0, xrgb8888 = 1, yuyv = 2, mono8 = 3 };
unsigned bytesPerPixel(ScanoutFormat format);
// The smallest stride the scan-out takes for `width` pixels: a line rounded up to 64 bytes.
inline std::uint32_t minimumStride(int width, ScanoutFormat format)
{
    return (std::uint32_t(width) * bytesPerPixel(format) + 63) / 64 * 64;
}

struct ScanoutConfig {
    std::array<std::uint64_t, 2> framebuffers{}; // DDR bus addresses, 64-byte aligned
    std::uint32_t stride = 0;                    // bytes per line, a multiple of 64
    ScanoutFormat format = ScanoutFormat::xrgb8888;
    std::uint32_t width = 0; // active width the stride must hold
    bool flipOnVsync = true;
};

struct ScanoutStatus {
    bool active = false;
    unsigned shown = 0;
    bool flipPending = false;
    std::uint32_t underruns = 0; // lines since the last status() (the register clears on read)
    std::uint32_t frameCount = 0;
};

class ScanoutDriver {
public:
    explicit ScanoutDriver(hal::MmioWindow& window) : window_(window) {}

    // Checks alignment, stride and 32-bit reach before writing; names the
    // field that is wrong.
    Status configure(const ScanoutConfig& config);
    Status start();
    Status stop();
    // Shows framebuffer `index` (0 or 1), at the next vertical blank with
    // FLIP_ON_VSYNC.
    Status show(unsigned index);
    Result<ScanoutStatus> status();

private:
    hal::MmioWindow& window_;
    bool flipOnVsync_ = true;
};

} // namespace camhead::drivers
