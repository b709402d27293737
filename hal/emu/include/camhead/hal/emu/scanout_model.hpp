// Model of the framebuffer scan-out: reads the shown framebuffer from DDR at every frame start.
#pragma once

#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/register_file.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::hal::emu {

// One frame as the scan-out sent it to the HDMI transmitter: the raw bytes
// of the framebuffer's active area in its own pixel format, lines packed
// (stride = width x bytes per pixel).
struct CapturedFrame {
    int width = 0;
    int height = 0;
    std::uint32_t format = 0; // scanout FORMAT.PIXEL code
    unsigned bytesPerPixel = 0;
    std::uint32_t frameNumber = 0; // FRAME_COUNT after this frame
    std::uint32_t framebuffer = 0; // FB_INDEX it came from
    std::vector<std::uint8_t> bytes;
};

// At each frame start of the timing controller (frameStart()), while
// enabled: a pending FB_INDEX is applied (FLIP_ON_VSYNC), then
// FB_ADDR[shown] is read with STRIDE and FORMAT over the timing's active
// area into the capture sink. A framebuffer that cannot be read (not in DDR,
// misaligned, stride too small) underruns every line: UNDERRUN_COUNT grows by
// the active height and nothing is captured.
class ScanoutModel final : public RegisterFileModel {
public:
    ScanoutModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory);

    // Called by the timing controller at the start of every frame.
    void frameStart(int activeWidth, int activeHeight);

    // The newest captured frames, oldest first, at most captureLimit() of them.
    const std::vector<CapturedFrame>& captures() const { return captures_; }
    std::vector<CapturedFrame> takeCaptures();
    void setCaptureLimit(std::size_t frames) { captureLimit_ = frames; }
    std::size_t captureLimit() const { return captureLimit_; }
    // Why the last frame underran, in words (empty after a good frame).
    const std::string& lastError() const { return lastError_; }

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void setStatus();

    EmuMemory& memory_;
    std::uint32_t shown_ = 0;
    bool flipPending_ = false;
    std::vector<CapturedFrame> captures_;
    std::size_t captureLimit_ = 4;
    std::string lastError_;
};

} // namespace camhead::hal::emu
