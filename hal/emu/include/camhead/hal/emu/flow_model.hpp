// Model of the flow IP: runs the fixed-point flow-filter datapath on a framebuffer in emulated DDR.
#pragma once

#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/kernels/flow_fixed.hpp"

#include <functional>
#include <optional>

namespace camhead::hal::emu {

// On CTRL.START the model reads the frame at IN_ADDR (RGB888, XRGB8888 or
// MONO8, colour to luma as the stitcher's MONO8), checks geometry and level
// parameters, and pushes it into camhead::kernels::FixedFlowKernel, the IP's
// datapath (fpga-bitstreams/panohead/ip/flow.json), which the golden model
// camhead::flow::FixedFlowFilter runs too. The filter state lives
// in the model between starts; a change of SIZE, LEVELS or LEVEL_* (or
// CTRL.CLEAR_STATE, SOFT_RESET) starts over from an unprimed state. The flow
// goes to OUT_ADDR as s9.6 pairs. Bad configurations stop the frame with an
// ERR_CODE and an error text (lastError) instead of a guess.
class FlowModel final : public RegisterFileModel {
public:
    FlowModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory, std::uint32_t maxWidth,
              std::uint32_t maxHeight, std::function<void()> raiseIrq);

    // Why the last frame stopped, in words (empty after a good frame).
    const std::string& lastError() const { return lastError_; }

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void runFrame();
    bool stop(std::uint32_t code, std::string why);

    EmuMemory& memory_;
    std::uint32_t maxWidth_, maxHeight_;
    std::function<void()> raiseIrq_;
    std::string lastError_;
    std::optional<kernels::FixedFlowKernel> filter_;
    std::vector<std::uint32_t> configuration_; // SIZE, LEVELS, LEVEL_* the filter was built with
    std::vector<std::uint8_t> luma_;
};

} // namespace camhead::hal::emu
