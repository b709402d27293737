// Driver of the flow IP: pyramid and per-level parameters, input framebuffer, flow buffer, one frame at a time.
#pragma once

#include "camhead/drivers/perf_counters.hpp"
#include "camhead/hal/dma.hpp"
#include "camhead/hal/event.hpp"
#include "camhead/hal/mmio.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace camhead::drivers {

// One pyramid level (level 0 is the input resolution).
struct FlowLevel {
    double gamma = 0.004;       // (intensity in [0, 1])^2; LEVEL_GAMMA u0.32
    double maxflow = 2.0;       // pixels per frame at this level; LEVEL_PARAMS.MAXFLOW u8.4
    unsigned smoothIterations = 2;
};

struct FlowConfig {
    int width = 0;
    int height = 0;
    std::vector<FlowLevel> levels; // 1 to 6
    unsigned border = 3;           // 0 to 15
    unsigned iterations = 1;       // 1 to 31
    bool propagateDeltas = false;
};

enum class FlowPixel : std::uint8_t { rgb888 = 0, xrgb8888 = 1, mono8 = 3 };

// A frame for the core: a panorama or ROI view framebuffer by bus address.
struct FlowInput {
    std::uint64_t busAddress = 0;
    std::uint32_t stride = 0;
    FlowPixel pixel = FlowPixel::rgb888;
};

using FlowPerf = IpPerf;

// Flow decoded from the core's buffer (s9.6 pairs) in pixels per frame, row-major.
struct FlowFrame {
    int width = 0;
    int height = 0;
    std::vector<float> u;
    std::vector<float> v;
};

class FlowDriver {
public:
    // `irq` may be null: then process() reads STATUS right after the start
    // (the emulated core completes within the write).
    FlowDriver(hal::MmioWindow& window, hal::EventSource* irq) : window_(window), irq_(irq) {}

    // Checks and programs SIZE, LEVELS and LEVEL_*; an error names the field.
    // The core starts over (unprimed) when these change.
    Status configure(const FlowConfig& config);
    // The flow buffer: 64-byte aligned, at least stride x height bytes;
    // stride 0 takes the smallest multiple of 64 holding 4 bytes per pixel.
    Status setOutput(hal::DmaBuffer& buffer, std::uint32_t stride = 0);
    // One frame; waits for done. An error names the IP's ERR_CODE.
    Status process(const FlowInput& input, hal::Nanos timeout);
    // Forget the previous frame: the next process() primes and gives zero flow.
    Status clearState();
    // The flow of the last frame from the output buffer.
    Result<FlowFrame> readFlow();
    Result<FlowPerf> perf();
    // STATUS.PRIMED: the core holds a previous frame.
    Result<bool> primed();

private:
    hal::MmioWindow& window_;
    hal::EventSource* irq_;
    hal::DmaBuffer* output_ = nullptr;
    FlowConfig config_;
    std::uint32_t outStride_ = 0;
};

} // namespace camhead::drivers
