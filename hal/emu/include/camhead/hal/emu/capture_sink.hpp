// The emulated HDMI monitor input: receives each scanned-out frame with its timing and checks it.
#pragma once

#include "camhead/hal/emu/adv7511_model.hpp"
#include "camhead/hal/emu/scanout_model.hpp"
#include "camhead/hal/emu/vtc_model.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::hal::emu {

// The timing on the wire, read from the timing controller at frame start.
struct WireTiming {
    std::uint32_t hActive = 0, hFrontPorch = 0, hSync = 0, hBackPorch = 0;
    std::uint32_t vActive = 0, vFrontPorch = 0, vSync = 0, vBackPorch = 0;
    std::uint32_t pixelClockKhz = 0;
    bool hsyncHigh = true;
    bool vsyncHigh = true;

    bool operator==(const WireTiming&) const = default;
    std::string describe() const; // "1920x1080 (2200x1125) 148500 kHz +h +v"
};

struct ReceivedFrame {
    std::uint64_t frame = 0; // frame-start number since the sink was attached
    WireTiming timing;
    CapturedFrame pixels;
};

// Attached after the scan-out to the timing controller's frame starts. Each
// frame start ticks the virtual monitor (scheduled hot-plugs happen), then
// the frame counts as shown when the transmitter sends video, the monitor
// accepts the timing (accept() list; empty accepts all) and the scan-out
// delivered pixels; otherwise as blank with the reason.
class HdmiCaptureSink {
public:
    HdmiCaptureSink(VtcModel& vtc, ScanoutModel& scanout, Adv7511Model* transmitter);
    HdmiCaptureSink(const HdmiCaptureSink&) = delete;
    HdmiCaptureSink& operator=(const HdmiCaptureSink&) = delete;

    void accept(std::vector<WireTiming> timings) { accepted_ = std::move(timings); }
    void setFrameLimit(std::size_t frames) { limit_ = frames; }

    const std::vector<ReceivedFrame>& frames() const { return frames_; }
    std::uint64_t framesSeen() const { return seen_; }
    std::uint64_t framesShown() const { return shown_; }
    std::uint64_t framesBlank() const { return seen_ - shown_; }
    // Why the newest blank frame was blank, e.g. "timing 800x600 ... not accepted".
    const std::string& lastBlankReason() const { return blankReason_; }

private:
    void frameStart();
    WireTiming wireTiming() const;

    VtcModel& vtc_;
    ScanoutModel& scanout_;
    Adv7511Model* transmitter_;
    std::vector<WireTiming> accepted_;
    std::vector<ReceivedFrame> frames_;
    std::size_t limit_ = 4;
    std::uint64_t seen_ = 0;
    std::uint64_t shown_ = 0;
    std::uint32_t lastScanoutFrame_ = 0;
    std::string blankReason_;
};

} // namespace camhead::hal::emu
