// Model of the ADV7511 HDMI transmitter (main and EDID I2C maps) and the virtual monitor on its cable.
#pragma once

#include "camhead/hal/emu/i2c_model.hpp"

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

namespace camhead::hal::emu {

// The monitor at the end of the HDMI cable: its EDID and whether the cable
// is plugged in, with hot-plug/unplug scheduled at given frame numbers.
class VirtualMonitor {
public:
    VirtualMonitor() = default;
    explicit VirtualMonitor(std::vector<std::uint8_t> edid) : edid_(std::move(edid)) {}
    static Result<VirtualMonitor> fromFile(const std::filesystem::path& path);

    const std::vector<std::uint8_t>& edid() const { return edid_; }
    bool connected() const { return connected_; }
    void plug(std::vector<std::uint8_t> edid);
    void plug() { setConnected(true); }
    void unplug() { setConnected(false); }

    // At the start of frame `frame` (frameTick() counts them) the cable is
    // unplugged, or plugged with `edid` (empty: the same monitor again).
    void scheduleUnplug(std::uint64_t frame);
    void schedulePlug(std::uint64_t frame, std::vector<std::uint8_t> edid = {});
    // One frame start of the source; applies what is scheduled for it.
    void frameTick();
    std::uint64_t frame() const { return frame_; }

    // The transmitter (and an HPD GPIO line) follow the hot-plug level.
    void onHotPlug(std::function<void(bool connected)> listener)
    {
        listeners_.push_back(std::move(listener));
    }

private:
    void setConnected(bool connected);

    std::vector<std::uint8_t> edid_;
    bool connected_ = true;
    std::uint64_t frame_ = 0;
    std::multimap<std::uint64_t, std::optional<std::vector<std::uint8_t>>> schedule_;
    std::vector<std::function<void(bool)>> listeners_;
};

// Register facts modelled (ADV7511 Programming Guide / Linux adv7511 driver):
// main map at 0x39 (PD/AD low); 0x41[6] power down (1 at reset); 0x42[6]
// HPD state, 0x42[5] monitor sense (TMDS termination seen, only while powered
// up); 0x43 EDID map address (8-bit form, reset 0x7e = 7-bit 0x3f); 0x94/0x95
// interrupt enables, 0x96/0x97 interrupts (write 1 to clear): 0x96[7] HPD
// changed, 0x96[6] monitor sense changed, 0x96[2] EDID ready; 0xc4 EDID
// segment (a write reads that 256-byte segment over DDC); 0xc8 DDC state (2
// = idle, EDID read); 0xf5/0xf6 chip id 0x75 0x11; 0x15[3:0] input id, 0x16
// input/output format, 0x18..0x2f CSC (0x18[7] enable, [6:5] scaling,
// 13-bit coefficients, 0x1a[5] update: coefficients latch when it clears),
// 0xaf[1] HDMI mode, 0xd6[7:6] HPD source.
//
// While HPD is low the chip holds most of its registers in reset: writes
// other than 0x41, 0x43, 0x94..0x97, 0xd6 are lost and an unplug resets
// them, so a driver must reprogram after every plug. The EDID map answers
// only while powered up with a monitor attached and an EDID read done.
class Adv7511Model final : public I2cDeviceModel {
public:
    static constexpr std::uint8_t mainAddress = 0x39;
    static constexpr std::uint8_t regPower = 0x41;
    static constexpr std::uint8_t regStatus = 0x42;
    static constexpr std::uint8_t regEdidAddress = 0x43;
    static constexpr std::uint8_t regInterrupt0 = 0x96;
    static constexpr std::uint8_t regEdidSegment = 0xc4;
    static constexpr std::uint8_t regDdcState = 0xc8;

    // segment: where the EDID map will be attached once 0x43 is programmed.
    Adv7511Model(std::string name, I2cSegment& segment, std::shared_ptr<VirtualMonitor> monitor);

    std::string modelName() const override { return "adv7511(" + name_ + ")"; }
    bool i2cAddressAck(I2cMessage::Direction direction) override;
    Status i2cWrite(std::span<const std::uint8_t> bytes) override;
    Status i2cRead(std::span<std::uint8_t> buffer) override;

    std::uint8_t reg(std::uint8_t address) const { return regs_[address]; }
    bool poweredUp() const { return !(regs_[regPower] & 0x40); }
    bool hotPlug() const { return monitor_ && monitor_->connected(); }
    VirtualMonitor& monitor() { return *monitor_; }

    // Why TMDS output would not show a correct picture now (not powered, no
    // monitor, a fixed register not at its datasheet value, unsupported
    // input format, YCbCr input to an RGB output without CSC); empty when
    // the chip sends video.
    std::string outputProblem() const;
    bool sendingVideo() const { return outputProblem().empty(); }

    // The active CSC applied to one 12-bit input triple (In1 = Cr/R, In2 =
    // Y/G, In3 = Cb/B), giving 12-bit R, G, B; identity when CSC is off.
    std::array<int, 3> convert(std::array<int, 3> in) const;

private:
    void hotPlugChanged(bool connected);
    void resetRegisters();
    void readEdidSegment();
    void setInterrupt(std::uint8_t bits);
    bool writableWithoutHpd(std::uint8_t address) const;
    void edidAddressChanged();

    class EdidMap;

    std::string name_;
    I2cSegment& segment_;
    std::shared_ptr<VirtualMonitor> monitor_;
    std::array<std::uint8_t, 256> regs_{};
    std::array<int, 12> csc_{}; // latched coefficients
    std::uint8_t pointer_ = 0;
    std::vector<std::uint8_t> edidBuffer_; // the segment last read over DDC
    bool edidValid_ = false;
    std::map<std::uint8_t, std::shared_ptr<EdidMap>> edidMaps_; // by 7-bit address
};

} // namespace camhead::hal::emu
