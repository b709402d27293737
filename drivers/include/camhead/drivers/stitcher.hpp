// Driver of the stitcher IP: LUT upload with CRC check, sources, framebuffers, one frame at a time;
// a frame is a list of LUT jobs (the panorama, then each view) over the same source frames.
#pragma once

#include "camhead/drivers/perf_counters.hpp"
#include "camhead/hal/dma.hpp"
#include "camhead/hal/event.hpp"
#include "camhead/hal/mmio.hpp"

#include <array>
#include <memory>
#include <optional>
#include <string>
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

// A view stitched after the panorama in every frame, from the same source frames: its own LUT
// (any grid, e.g. rectilinear) and its own pair of framebuffers (stitcher.json "Job list").
struct StitcherViewOutput {
    std::array<const hal::DmaBuffer*, 2> framebuffers{};
    std::uint32_t stride = 0; // bytes per line, multiple of 64; 0: smallest for RGB888
};

// One LUT job of the last frame: its output size and PERF_* as the IP counted that run.
struct StitcherJobPerf {
    int width = 0, height = 0;
    StitcherPerf perf;
};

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
    // the LUT); waits for done. With views, the panorama runs first, then each view: the LUT,
    // output size and framebuffer registers are programmed again before each START (each job
    // waits up to `timeout`). An error names the IP's ERR_CODE (and the view).
    Status stitch(std::span<const std::uint64_t> sources, hal::Nanos timeout);

    // Adds a view job (after loadLut and configureOutput): its LUT is checked like loadLut's
    // (K, cameras: the same camera order as the panorama's) and copied into its own DMA buffer.
    // Returns the view's index.
    Result<std::size_t> addView(std::span<const std::uint8_t> lutFile, unsigned maxK, const StitcherViewOutput& output);
    // Replaces a view's LUT between frames (a view moved); the size must stay (its framebuffers
    // do). On an error the old LUT stays.
    Status replaceViewLut(std::size_t view, std::span<const std::uint8_t> lutFile, unsigned maxK);
    void clearViews();
    std::size_t viewCount() const { return views_.size(); }
    int viewWidth(std::size_t view) const { return views_.at(view).width; }
    int viewHeight(std::size_t view) const { return views_.at(view).height; }
    std::uint32_t viewStride(std::size_t view) const { return views_.at(view).stride; }
    // Framebuffer (0 or 1 of its StitcherViewOutput) the view's last frame went to.
    unsigned viewLastFramebuffer(std::size_t view) const { return views_.at(view).last; }
    // The jobs of the last frame (the panorama first): the stitcher's time per frame is their sum.
    const std::vector<StitcherJobPerf>& lastJobs() const { return lastJobs_; }
    // Framebuffer the last frame went to.
    unsigned lastFramebuffer() const { return lastFramebuffer_; }
    Result<StitcherPerf> perf();

    int outputWidth() const { return width_; }
    int outputHeight() const { return height_; }
    std::uint32_t outputStride() const { return outStride_; }
    unsigned cameraCount() const { return cameras_; }

private:
    // A LUT in its DMA buffer, as LUT_* and OUT_WIDTH/OUT_HEIGHT take it.
    struct LoadedLut {
        std::unique_ptr<hal::DmaBuffer> buffer;
        std::uint32_t size = 0, crc = 0, k = 0;
        int width = 0, height = 0;
        unsigned cameras = 0, blend = 0;
    };
    struct View {
        LoadedLut lut;
        int width = 0, height = 0;
        std::array<std::uint64_t, 2> out{};
        std::uint32_t stride = 0;
        unsigned next = 0, last = 0;
    };
    Result<LoadedLut> upload(std::span<const std::uint8_t> lutFile, unsigned maxK);
    Status programLut(const LoadedLut& lut);
    Status program(const LoadedLut& lut, const std::array<std::uint64_t, 2>& out, std::uint32_t stride,
                   unsigned next, bool autoFlip);
    Status run(unsigned blend, hal::Nanos timeout, const std::string& job);

    hal::MmioWindow& window_;
    hal::EventSource* irq_;
    hal::DmaAllocator& dma_;
    LoadedLut panorama_;
    int width_ = 0;
    int height_ = 0;
    unsigned cameras_ = 0;
    unsigned blend_ = 0; // the LUT header's BLEND, written to CTRL.BLEND with every START
    std::uint32_t outStride_ = 0;
    unsigned lastFramebuffer_ = 0;
    bool hdr_ = false;
    unsigned multibandLevels_ = 0;
    std::array<std::uint64_t, 2> outAddr_{};
    unsigned next_ = 0;              // the panorama's OUT_INDEX.NEXT
    bool registersHoldPanorama_ = true;
    std::vector<View> views_;
    std::vector<StitcherJobPerf> lastJobs_;
    std::optional<StitcherFrameStats> panoramaStats_; // HDR_STAT_* read after the panorama's job
};

} // namespace camhead::drivers
