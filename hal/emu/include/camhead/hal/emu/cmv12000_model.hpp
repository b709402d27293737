// Bus side and physics of a CMOSIS CMV12000-like SPI image sensor.
#pragma once

#include "camhead/hal/emu/sensor_pins.hpp"
#include "camhead/hal/emu/optics.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"
#include "camhead/hal/emu/spi_model.hpp"
#include "camhead/hal/emu/virtual_clock.hpp"

#include <array>
#include <memory>

namespace camhead::hal::emu {

// Pixel array: 4096 x 3072 on the part; tests use a smaller one so frames
// stay cheap (the register facts are unchanged).
struct Cmv12000Geometry {
    int columns = 4096;
    int rows = 3072;
};

// Public CMV12000 register facts: 128 registers of 16 bits behind a 7-bit
// address. One access is three bytes under chip select: bit 7 of the first
// byte is 1 for a write and 0 for a read, bits 6..0 the address, then 16 data
// bits MSB first (on MISO for a read). A transfer may hold several accesses.
// The part answers only while powered and out of reset (SYS_RES_N high).
// A rising edge on FRAME_REQ takes Number_frames frames.
//
// Physics side: exposure = ((Exp_time - 1) (Setting_4 + 1) + 34 Setting_1[7:0]
// + 1) x bits / 300 MHz (the LVDS clock); Exp_time2 exposes alternate pairs
// of rows in dual-exposure mode; analog gain from PGA_gain {0:1x, 1:2x, 3:3x,
// 7:4x}, divided by 3 with PGA_div; Bit_mode 0/1/2 = 12/10/8 bits. The
// black level of SensorPhysics is given at its adcBits and scales with the
// bit mode. Between frames every data channel carries Training_pattern.
class Cmv12000Model final : public SpiDeviceModel {
public:
    static constexpr std::uint8_t regNumberLines = 1;
    static constexpr std::uint8_t regImageMode = 68;    // Color[0], Sub_en[1], Bin_en[2]
    static constexpr std::uint8_t regExposureMode = 70; // Exp_ext[0], Exp_dual[1]
    static constexpr std::uint8_t regExpTime = 71;      // [15:0]; 72 holds [23:16]
    static constexpr std::uint8_t regExpTime2 = 73;     // [15:0]; 74 holds [23:16]
    static constexpr std::uint8_t regNumberSlopes = 79;
    static constexpr std::uint8_t regNumberFrames = 80;
    static constexpr std::uint8_t regSetting1 = 82;        // [7:0] FOT overlap, [15:8] FOT length
    static constexpr std::uint8_t regSetting4 = 85;        // line time in LVDS words - 1
    static constexpr std::uint8_t regTrainingPattern = 89; // [11:0] pattern, [15] Black_col_en
    static constexpr std::uint8_t regPgaGain = 115;        // [2:0] PGA_gain, [3] PGA_div
    static constexpr std::uint8_t regAdcRange = 116;       // [9:0] ADC ramp slope
    static constexpr std::uint8_t regDigitalGain = 117;
    static constexpr std::uint8_t regBitMode = 118;     // [1:0] 0 12-bit, 1 10-bit, 2 8-bit
    static constexpr std::uint8_t regTemperature = 127; // read-only
    static constexpr std::uint16_t adcRangeModelled = 0x03ff;
    static constexpr double lvdsHz = 300e6;
    static constexpr double referenceExposureUs = 10'000;
    // Time after SYS_RES_N rises before the first SPI access is answered
    // (the model's figure, a conservative one).
    static constexpr Nanos resetDelay{std::chrono::microseconds(10)};

    using ArrayGeometry = Cmv12000Geometry;

    Cmv12000Model(std::string name, VirtualClock& clock, ArrayGeometry array = {});

    std::string modelName() const override { return "cmv12000(" + name_ + ")"; }
    Status spiCheckConfig(const SpiConfig& config) override;
    Status spiTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) override;

    // Physical levels of the supply enable, SYS_RES_N (active low) and FRAME_REQ.
    void setPowerPin(int level);
    void setResetPin(int level);
    void setFrameRequestPin(int level);

    std::uint16_t reg(std::uint8_t address) const { return registers_.at(address & 0x7fu); }
    bool powered() const { return pins_.powered(); }
    bool ready() const;
    std::uint32_t framesPending() const { return framesPending_; }
    bool streaming() const { return ready() && framesPending_ > 0; }

    void setOptics(std::shared_ptr<const SensorOptics> optics) { optics_ = std::move(optics); }
    void setScene(std::shared_ptr<const RadianceMap> scene) { scene_ = std::move(scene); }
    void setPhysics(const SensorPhysics& physics) { physics_ = physics; }
    void setBayer(bool bayer) { bayer_ = bayer; }
    // The on-chip temperature sensor's reading (register 127).
    void setTemperatureCode(std::uint16_t code) { registers_[regTemperature] = code; }

    // 12, 10 or 8; 0 for the reserved Bit_mode 3.
    unsigned bitDepth() const;
    double exposureUs() const { return exposureUs(regExpTime); }
    double exposure2Us() const { return exposureUs(regExpTime2); }
    bool dualExposure() const { return (registers_[regExposureMode] >> 1) & 1u; }
    // Analog gain; 0 for a PGA code the part does not document.
    double analogGain() const;
    Nanos frameTime() const;

    // What every data channel sends between frames (link training).
    Result<std::uint16_t> idleWord() const;

    // Renders the next requested frame. Refused (Errc::refused, naming what
    // is wrong) unless powered, out of reset, a frame was requested and the
    // registers describe a mode the model renders.
    Result<RawFrame> captureFrame();

private:
    void resetRegisters();
    double exposureUs(std::uint8_t reg) const;
    Status checkFrameConfig() const;
    Status access(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx);

    std::string name_;
    VirtualClock& clock_;
    ArrayGeometry array_;
    std::array<std::uint16_t, 128> registers_{};
    bool frameRequestHigh_ = false;
    SensorPins pins_;
    std::uint32_t framesPending_ = 0;

    std::shared_ptr<const SensorOptics> optics_;
    std::shared_ptr<const RadianceMap> scene_;
    SensorPhysics physics_;
    bool bayer_ = true;
    std::uint64_t sequence_ = 0;
    SensorRenderer renderer_;
};

} // namespace camhead::hal::emu
