// Bus side of a Sony IMX219-like image sensor (register file, power, XCLR).
#pragma once

#include "camhead/hal/emu/i2c_model.hpp"
#include "camhead/hal/emu/virtual_clock.hpp"

#include <array>
#include <optional>

namespace camhead::hal::emu {

// Public IMX219 register facts: 16-bit register addresses, big-endian values,
// auto-increment; CHIP_ID 0x0219 at 0x0000; MODE_SELECT 0x0100 (0 standby,
// 1 streaming); SOFTWARE_RESET 0x0103. The sensor answers only while powered
// and out of reset (XCLR high) for at least xclrDelay.
class Imx219Model final : public I2cDeviceModel {
public:
    static constexpr std::uint16_t regChipId = 0x0000;
    static constexpr std::uint16_t regModeSelect = 0x0100;
    static constexpr std::uint16_t regSoftwareReset = 0x0103;
    static constexpr std::uint16_t chipId = 0x0219;
    // Start-up time after XCLR rises (the Linux imx219 driver waits 6.2 ms).
    static constexpr Nanos xclrDelay{std::chrono::microseconds(6200)};

    Imx219Model(std::string name, VirtualClock& clock);

    std::string modelName() const override { return "imx219(" + name_ + ")"; }
    bool i2cAddressAck(I2cMessage::Direction direction) override;
    Status i2cWrite(std::span<const std::uint8_t> bytes) override;
    Status i2cRead(std::span<std::uint8_t> buffer) override;

    // Physical levels of the supply enable and XCLR (active-low reset) pins.
    void setPowerPin(int level);
    void setXclrPin(int level);

    bool streaming() const { return registers_[regModeSelect] & 1u; }
    std::uint8_t reg(std::uint16_t address) const { return registers_[address]; }

private:
    void resetRegisters();
    bool ready() const;

    std::string name_;
    VirtualClock& clock_;
    std::array<std::uint8_t, 0x10000> registers_{};
    std::uint16_t pointer_ = 0;
    bool powered_ = false;
    bool xclrHigh_ = false;
    Nanos readyAt_{Nanos::max()};
};

} // namespace camhead::hal::emu
