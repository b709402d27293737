// Driver of the camera receiver IP: geometry, format, DDR ring, statistics, errors.
#pragma once

#include "camhead/hal/dma.hpp"
#include "camhead/hal/mmio.hpp"

#include <array>

namespace camhead::drivers {

struct CamrxConfig {
    int width = 0;
    int height = 0;
    bool bayer = true; // RAW10 Bayer RGGB (demosaiced to RGB48) or MONO10
    std::array<const hal::DmaBuffer*, 3> ring{};
    std::uint32_t stride = 0; // bytes per line in a slot; 0: the smallest multiple of 64
    // STAT_CLIP_THRESH in 10-bit codes: at or below `clipLow` a pixel is at the noise floor
    // (black level 64 plus noise), at or above `clipHigh` it is saturated. The same codes
    // as the stitcher's HDR_CLIP defaults, so receiver and panorama statistics agree. (The
    // register's reset, 16/4080, suits 12-bit codes: a 10-bit pixel would never count.)
    std::uint32_t clipLow = 80;
    std::uint32_t clipHigh = 1015;
};

struct CamrxStats {
    std::uint32_t frame = 0; // FRAME_COUNT the statistics belong to
    double mean = 0;         // codes
    std::uint32_t clipHigh = 0;
    std::uint32_t clipLow = 0;
    std::array<std::uint32_t, 64> histogram{};
};

class CamrxDriver {
public:
    explicit CamrxDriver(hal::MmioWindow& window) : window_(window) {}

    static std::uint32_t bytesPerPixel(bool bayer) { return bayer ? 6 : 2; }
    static std::uint32_t minimumStride(int width, bool bayer);

    // Program while disabled; checks the ring slots can hold a frame.
    Status configure(const CamrxConfig& config);
    Status enable(bool on);
    Result<std::uint32_t> frameCount();
    // Bus address of the last completely written slot; not_found before the first frame.
    Result<std::uint64_t> lastFrameAddress();
    // Reads the statistics; mismatch when a new frame tore them (STAT_FRAME changed).
    Result<CamrxStats> readStatistics();
    // ERR_FLAGS, cleared by writing them back.
    Result<std::uint32_t> takeErrors();

    std::uint32_t stride() const { return stride_; }

private:
    hal::MmioWindow& window_;
    std::array<std::uint64_t, 3> slots_{};
    std::uint32_t stride_ = 0;
};

} // namespace camhead::drivers
