// Driver of the video timing controller (vtc IP): program a mode, start, lock and frame status.
#pragma once

#include "camhead/hal/clock.hpp"
#include "camhead/hal/mmio.hpp"

namespace camhead::drivers {

// One mode as the VTC takes it (the output layer converts its VideoTiming).
struct VtcTiming {
    std::uint32_t hActive = 0, hFrontPorch = 0, hSync = 0, hBackPorch = 0;
    std::uint32_t vActive = 0, vFrontPorch = 0, vSync = 0, vBackPorch = 0;
    std::uint32_t pixelClockKhz = 0;
    bool hsyncPositive = true;
    bool vsyncPositive = true;
};

struct VtcStatus {
    bool enabled = false;
    bool locked = false;
    bool inVblank = false;
    std::uint32_t frameCount = 0;
};

class VtcDriver {
public:
    // Pixel clock synthesiser lock time budget.
    static constexpr hal::Nanos lockTimeout{std::chrono::milliseconds(50)};

    VtcDriver(hal::MmioWindow& window, hal::Clock& clock) : window_(window), clock_(clock) {}

    // Stops the generator, writes the timing, checks H_TOTAL/V_TOTAL read
    // back as the sum of the widths and waits for LOCKED; the errors name
    // the register or the lock.
    Status program(const VtcTiming& timing);
    Status start();
    Status stop();
    Result<VtcStatus> status();

private:
    hal::MmioWindow& window_;
    hal::Clock& clock_;
};

} // namespace camhead::drivers
