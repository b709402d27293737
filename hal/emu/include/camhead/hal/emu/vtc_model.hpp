// Model of the video timing controller: programmed timings, lock, vertical syncs in virtual time.
#pragma once

#include "camhead/hal/emu/register_file.hpp"
#include "camhead/hal/emu/virtual_clock.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace camhead::hal::emu {

// H_TOTAL and V_TOTAL follow the programmed active, porch and sync widths.
// STATUS.LOCKED is set while the timing is consistent (every width non-zero,
// totals within 16384, pixel clock 10..600 MHz, refresh 1..240 Hz); the
// synthesiser relocks at once. While enabled and locked a frame starts
// every H_TOTAL x V_TOTAL pixel clocks: FRAME_COUNT counts it and the
// listeners (the scan-out) see it; IN_VBLANK follows virtual time.
class VtcModel final : public RegisterFileModel {
public:
    using FrameListener = std::function<void(int activeWidth, int activeHeight)>;

    VtcModel(std::string instance, const regs::IpCore& ip, VirtualClock& clock);
    ~VtcModel() override;
    VtcModel(const VtcModel&) = delete;
    VtcModel& operator=(const VtcModel&) = delete;

    void onFrameStart(FrameListener listener) { listeners_.push_back(std::move(listener)); }

    bool locked() const;
    // Why the timing is not locked, in words (empty while locked).
    const std::string& lockProblem() const { return lockProblem_; }
    // H_TOTAL x V_TOTAL pixel clocks; zero while not locked.
    Nanos framePeriod() const;

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void onRead(const regs::Register& reg) override;
    void update();
    void schedule();
    void frameStart();

    VirtualClock& clock_;
    std::vector<FrameListener> listeners_;
    std::optional<VirtualClock::TimerId> timer_;
    Nanos frameStartedAt_{0};
    bool started_ = false;
    std::string lockProblem_;
};

} // namespace camhead::hal::emu
