// Driver of the stitcher IP: LUT upload with CRC check, sources, framebuffers, one frame at a time.
#pragma once

#include "camhead/drivers/perf_counters.hpp"
#include "camhead/hal/dma.hpp"
#include "camhead/hal/event.hpp"
#include "camhead/hal/mmio.hpp"

#include <array>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>
#include <span>

namespace camhead::drivers {

enum class Tonemap : std::uint8_t { clip = 0, reinhard = 1, log = 2 };

struct StitcherOutput {
    std::array<const hal::DmaBuffer*, 2> framebuffers{};
    std::uint32_t stride = 0; // bytes per line, multiple of 64; 0: smallest for RGB888
    // Tone mapping: CLIP at white 1.0 with the sRGB curve reproduces an LDR scene.
    Tonemap tonemap = Tonemap::clip;
    double tonemapScale = 1.0;
    double tonemapWhite = 1.0;
    bool gamma = true;
    // MB_CTRL: 0 blends with the LUT's weights; 1..6 multi-band blending with that many
    // pyramid levels (multiband.md), not together with the HDR merge.
    unsigned multibandLevels = 0;
};

enum class HdrWeight : std::uint8_t { hat = 0, sat = 1, flat = 2 };

// HDR merge in the stitcher (HDR_CTRL, HDR_CLIP, RESPONSE_DATA).
struct StitcherHdr {
    bool enable = false;          // CTRL.HDR_ENABLE on every stitch
    HdrWeight weight = HdrWeight::hat;
    std::vector<std::uint32_t> inverseResponse; // 4096 u8.24 entries; empty: linear path
    unsigned clipLow = 80;    // noise-floor code of the statistics
    unsigned clipHigh = 1015; // saturation code
};

// HDR_STAT_* of the last frame, before tone mapping.
struct StitcherFrameStats {
    std::uint32_t covered = 0;
    std::uint32_t clipHigh = 0;
    std::uint32_t clipLow = 0;
    double radianceMin = 0; // correctly exposed, relative to the reference exposure
    double radianceMax = 0;
    double clippedHighFraction() const { return covered ? double(clipHigh) / covered : 0; }
    double clippedLowFraction() const { return covered ? double(clipLow) / covered : 0; }
    // log2(max / min); 0 without correctly exposed samples.
    double dynamicRangeStops() const;
};

struct StitcherSources {
    int width = 0;
    int height = 0;
    std::uint32_t stride = 0; // receivers' RGB48 stride
    unsigned black = 64;      // source black level in codes
    unsigned bits = 10;
};

using StitcherPerf = IpPerf;

class StitcherDriver {
public:
    // `irq` may be null: then stitch() polls STATUS on `clock`-free retries.
    StitcherDriver(hal::MmioWindow& window, hal::EventSource* irq, hal::DmaAllocator& dma)
        : window_(window), irq_(irq), dma_(dma)
    {
    }

    // Copies a LUT file (header included) into a DMA buffer and programs its
    // address, size, K, expected CRC (from the header) and output geometry.
    // The IP checks the CRC at the next start.
    Status loadLut(std::span<const std::uint8_t> lutFile, unsigned maxK);
    // Bytes per line of a panorama framebuffer (RGB888, lines 64-byte aligned) `width` wide.
    static std::uint32_t framebufferStride(int width) { return (std::uint32_t(width) * 3 + 63) / 64 * 64; }
    Status configureSources(const StitcherSources& sources);
    Status configureOutput(const StitcherOutput& output);
    // Loads the response table (when given) and the merge configuration.
    Status configureHdr(const StitcherHdr& hdr);
    // 1 / exposure of each camera relative to the reference exposure
    // (HDR_INV_EXPOSURE, u16.16), for the next stitch; at most 8.
    Status setInverseExposures(std::span<const double> inverseExposure);
    Result<StitcherFrameStats> frameStats();

    // One frame from the given source frames (bus addresses, camera order of
    // the LUT); waits for done. An error names the IP's ERR_CODE.
    Status stitch(std::span<const std::uint64_t> sources, hal::Nanos timeout);
    // Framebuffer the last frame went to.
    unsigned lastFramebuffer() const { return lastFramebuffer_; }
    Result<StitcherPerf> perf();

    int outputWidth() const { return width_; }
    int outputHeight() const { return height_; }
    std::uint32_t outputStride() const { return outStride_; }
    unsigned cameraCount() const { return cameras_; }

private:
    hal::MmioWindow& window_;
    hal::EventSource* irq_;
    hal::DmaAllocator& dma_;
    std::unique_ptr<hal::DmaBuffer> lut_;
    int width_ = 0;
    int height_ = 0;
    unsigned cameras_ = 0;
    unsigned blend_ = 0; // the LUT header's BLEND, written to CTRL.BLEND with every START
    std::uint32_t outStride_ = 0;
    unsigned lastFramebuffer_ = 0;
    bool hdr_ = false;
    unsigned multibandLevels_ = 0;
};

} // namespace camhead::drivers
