// Driver of the stitcher IP: LUT upload with CRC check, sources, framebuffers, one frame at a time.
#pragma once

#include "camhead/hal/dma.hpp"
#include "camhead/hal/event.hpp"
#include "camhead/hal/mmio.hpp"

#include <array>
#include <memory>
#include <span>

namespace camhead::drivers {

struct StitcherOutput {
    std::array<const hal::DmaBuffer*, 2> framebuffers{};
    std::uint32_t stride = 0; // bytes per line, multiple of 64; 0: smallest for RGB888
    // Tone mapping: CLIP at white 1.0 with the sRGB curve reproduces an LDR scene.
    double tonemapScale = 1.0;
    double tonemapWhite = 1.0;
    bool gamma = true;
};

struct StitcherSources {
    int width = 0;
    int height = 0;
    std::uint32_t stride = 0; // receivers' RGB48 stride
    unsigned black = 64;      // source black level in codes
    unsigned bits = 10;
};

struct StitcherPerf {
    std::uint32_t cycles = 0;
    std::uint32_t ddrReadBytes = 0;
    std::uint32_t ddrWriteBytes = 0;
    std::uint32_t frames = 0;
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
    Status configureSources(const StitcherSources& sources);
    Status configureOutput(const StitcherOutput& output);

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
    std::uint32_t outStride_ = 0;
    unsigned lastFramebuffer_ = 0;
};

} // namespace camhead::drivers
