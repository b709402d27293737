// IMX219-like sensor model: register pointer, reset and power behaviour.
#include "camhead/hal/emu/imx219_model.hpp"

namespace camhead::hal::emu {

Imx219Model::Imx219Model(std::string name, VirtualClock& clock)
    : name_(std::move(name)), clock_(clock)
{
    resetRegisters();
}

void Imx219Model::resetRegisters()
{
    registers_.fill(0);
    registers_[regChipId] = chipId >> 8;
    registers_[regChipId + 1] = chipId & 0xff;
    pointer_ = 0;
}

bool Imx219Model::ready() const { return powered_ && xclrHigh_ && clock_.now() >= readyAt_; }

bool Imx219Model::i2cAddressAck(I2cMessage::Direction) { return ready(); }

Status Imx219Model::i2cWrite(std::span<const std::uint8_t> bytes)
{
    if (bytes.size() < 2)
        return fail(Errc::refused, "a write needs a 16-bit register address (got " +
                                       std::to_string(bytes.size()) + " bytes)");
    pointer_ = static_cast<std::uint16_t>(bytes[0] << 8 | bytes[1]);
    for (std::size_t i = 2; i < bytes.size(); ++i) {
        const std::uint16_t address = pointer_++;
        if (address == regChipId || address == regChipId + 1)
            return fail(Errc::refused, "CHIP_ID at " + hex(address, 4) + " is read-only");
        if (address == regSoftwareReset && (bytes[i] & 1u)) {
            resetRegisters();
            return ok();
        }
        registers_[address] = bytes[i];
    }
    return ok();
}

Status Imx219Model::i2cRead(std::span<std::uint8_t> buffer)
{
    for (auto& byte : buffer)
        byte = registers_[pointer_++];
    return ok();
}

void Imx219Model::setPowerPin(int level)
{
    powered_ = level != 0;
    if (!powered_) {
        resetRegisters();
        readyAt_ = Nanos::max();
    }
}

void Imx219Model::setXclrPin(int level)
{
    const bool high = level != 0;
    if (high && !xclrHigh_)
        readyAt_ = clock_.now() + xclrDelay;
    if (!high) {
        resetRegisters();
        readyAt_ = Nanos::max();
    }
    xclrHigh_ = high;
}

} // namespace camhead::hal::emu
