// Model of the XADC-style system monitor: readings set by the physics side, alarms on thresholds.
#pragma once

#include "camhead/hal/emu/register_file.hpp"

namespace camhead::hal::emu {

// Readings are 16-bit left-justified XADC codes (12 significant bits):
// temperature code = (C + 273.15) x 65536 / 503.975, supply code = V / 3 x
// 65536. Every reading or threshold change re-evaluates ALARM: TEMP raises
// above TEMP_UPPER and clears only below TEMP_LOWER (hysteresis), OVER_TEMP
// follows OT_UPPER, each supply alarms outside [LOWER, UPPER]. TEMP_MAX and
// TEMP_MIN track the extremes. The model starts at 45 C and nominal supplies.
class SysmonModel final : public RegisterFileModel {
public:
    enum class Supply : std::uint8_t { vccint, vccaux, vccbram };

    SysmonModel(std::string instance, const regs::IpCore& ip);

    // Physics side.
    void setTemperatureC(double celsius);
    void setSupplyV(Supply supply, double volts);

    static std::uint32_t temperatureCode(double celsius);
    static std::uint32_t supplyCode(double volts);
    static double celsius(std::uint32_t code);
    static double volts(std::uint32_t code);

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void evaluateAlarms();
};

} // namespace camhead::hal::emu
