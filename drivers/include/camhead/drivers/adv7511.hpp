// Driver of the Analog Devices ADV7511 HDMI transmitter (I2C): power, HPD, EDID, input format and CSC.
#pragma once

#include "camhead/drivers/pca9548.hpp"
#include "camhead/hal/clock.hpp"
#include "camhead/hal/gpio.hpp"
#include "camhead/hal/i2c.hpp"

#include <array>
#include <vector>

namespace camhead::drivers {

struct Adv7511Wiring {
    hal::I2cBus* bus = nullptr;
    std::uint8_t address = 0x39;     // main map (PD/AD pin low; 0x3d when high)
    std::uint8_t edidAddress = 0x3f; // where the EDID map is programmed (0x43)
    Pca9548* mux = nullptr;
    unsigned muxChannel = 0;
    hal::GpioLine* hotPlug = nullptr; // HPD routed to a GPIO too; null: 0x42 only
};

// The pixel bus from the FPGA and what the TMDS link carries.
struct Adv7511Video {
    enum class Input : std::uint8_t { rgb444, ycbcr422 };
    Input input = Input::rgb444;
    bool hdmi = true;          // false: DVI (no infoframes), for DVI monitors
    bool aspect16x9 = true;
    bool hsyncPositive = true; // the mode's polarities (the FPGA drives them high)
    bool vsyncPositive = true;
};

struct MonitorSense {
    bool hotPlug = false;      // HPD pin high: a sink is attached
    bool monitorSense = false; // its TMDS termination is seen (only when powered)
};

class Adv7511 {
public:
    static constexpr std::uint8_t regChipRevision = 0x00;
    static constexpr std::uint8_t regInputId = 0x15;
    static constexpr std::uint8_t regVideoInput1 = 0x16;
    static constexpr std::uint8_t regVideoInput2 = 0x17;
    static constexpr std::uint8_t regCscBase = 0x18;
    static constexpr std::uint8_t regPower = 0x41;
    static constexpr std::uint8_t regStatus = 0x42;
    static constexpr std::uint8_t regEdidAddress = 0x43;
    static constexpr std::uint8_t regInterruptEnable0 = 0x94;
    static constexpr std::uint8_t regInterrupt0 = 0x96;
    static constexpr std::uint8_t regHdmiConfig = 0xaf;
    static constexpr std::uint8_t regEdidSegment = 0xc4;
    static constexpr std::uint8_t regDdcState = 0xc8;
    static constexpr std::uint8_t regPower2 = 0xd6;
    static constexpr std::uint8_t regChipIdHigh = 0xf5;
    static constexpr std::uint8_t regChipIdLow = 0xf6;
    static constexpr std::uint16_t chipId = 0x7511;
    static constexpr std::uint8_t interruptHotPlug = 0x80;
    static constexpr std::uint8_t interruptMonitorSense = 0x40;
    static constexpr std::uint8_t interruptEdidReady = 0x04;
    // 1080p60 is the top of the ADV7511 (165 MHz TMDS).
    static constexpr std::uint32_t maxPixelClockKhz = 165000;
    static constexpr hal::Nanos edidTimeout{std::chrono::milliseconds(200)};

    Adv7511(const Adv7511Wiring& wiring, hal::Clock& clock) : wiring_(wiring), clock_(clock) {}

    // Reads the chip id (0xf5/0xf6); mismatch names the value found.
    Result<std::uint16_t> identify();
    Result<MonitorSense> sense();
    // Power up (0x41[6] clear, HPD from both sources), then the datasheet's
    // fixed register writes, EDID map address and interrupt enables. The
    // chip holds these in reset while HPD is low: refused (naming HPD)
    // without a monitor; call again after every plug.
    Status powerUp();
    Status powerDown();
    // The whole EDID: segment 0 (and more for >2 blocks) over DDC through
    // the EDID map, 64 bytes per transfer, waiting for EDID-ready.
    Result<std::vector<std::uint8_t>> readEdid();
    // Input id and style, 8-bit depth, 4:4:4 RGB output, CSC (BT.709
    // limited YCbCr to full-range RGB for YCbCr input, off for RGB),
    // aspect ratio, sync polarity and HDMI/DVI mode.
    Status configureVideo(const Adv7511Video& video);
    // Reads and clears the HPD interrupt: true when the cable changed since
    // the last call (an unplug, a plug or a replug pulse).
    Result<bool> takeHotPlugEvent();

    // The 12 CSC coefficients (A1..A4, B1..B4, C1..C4; 13-bit, scaling 4)
    // for BT.709 limited-range YCbCr to full-range RGB.
    static std::array<std::uint16_t, 12> ycbcr709ToRgbCoefficients();

private:
    Status route();
    Result<std::uint8_t> read(std::uint8_t reg);
    Status write(std::uint8_t reg, std::uint8_t value);
    Status update(std::uint8_t reg, std::uint8_t mask, std::uint8_t value);

    Adv7511Wiring wiring_;
    hal::Clock& clock_;
};

} // namespace camhead::drivers
