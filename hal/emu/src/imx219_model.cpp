// IMX219-like sensor model: register pointer, reset and power behaviour.
#include "camhead/hal/emu/imx219_model.hpp"

#include <algorithm>

namespace camhead::hal::emu {

Imx219Model::Imx219Model(std::string name, VirtualClock& clock)
    : name_(std::move(name)), clock_(clock)
{
    resetRegisters();
}

void Imx219Model::resetRegisters()
{
    registers_.fill(0);
    auto set16 = [this](std::uint16_t address, std::uint16_t value) {
        registers_[address] = static_cast<std::uint8_t>(value >> 8);
        registers_[address + 1] = static_cast<std::uint8_t>(value);
    };
    set16(regChipId, chipId);
    // Power-on defaults: full 3280x2464 readout, no binning, 30 fps timing.
    set16(regFrameLength, 3526);
    set16(regLineLength, 3448);
    set16(regCoarseIntegration, 0x03e8);
    set16(regXOutputSize, 3280);
    set16(regYOutputSize, 2464);
    set16(regDigitalGain, 0x0100);
    pointer_ = 0;
}

std::uint32_t Imx219Model::reg16(std::uint16_t address) const
{
    return std::uint32_t(registers_[address]) << 8 | registers_[std::uint16_t(address + 1)];
}

double Imx219Model::exposureUs() const
{
    return reg16(regCoarseIntegration) * double(reg16(regLineLength)) / pixelRateHz * 1e6;
}

double Imx219Model::analogGain() const
{
    return 256.0 / (256.0 - registers_[regAnalogGain]);
}

double Imx219Model::digitalGain() const { return reg16(regDigitalGain) / 256.0; }

Nanos Imx219Model::frameTime() const
{
    const double seconds = reg16(regFrameLength) * double(reg16(regLineLength)) / pixelRateHz;
    return Nanos(static_cast<std::int64_t>(seconds * 1e9));
}

Status Imx219Model::checkStreamingConfig() const
{
    const std::string who = modelName() + ": ";
    if (!ready())
        return fail(Errc::refused, who + "frame requested while " +
                                       pins_.notReady());
    if (!streaming())
        return fail(Errc::refused, who + "frame requested in standby (MODE_SELECT is 0)");
    if (!optics_)
        return fail(Errc::refused, who + "no calibrated optics attached");
    const auto width = reg16(regXOutputSize), height = reg16(regYOutputSize);
    if (int(width) != optics_->width() || int(height) != optics_->height())
        return fail(Errc::refused, who + "output " + std::to_string(width) + "x" +
                                       std::to_string(height) + " is not the calibrated " +
                                       std::to_string(optics_->width()) + "x" +
                                       std::to_string(optics_->height()) + " mode");
    const unsigned expectBinning = width * 2 <= 3280 ? 1u : 0u;
    if (registers_[regBinningH] != expectBinning || registers_[regBinningV] != expectBinning)
        return fail(Errc::refused, who + "binning " + std::to_string(registers_[regBinningH]) +
                                       "/" + std::to_string(registers_[regBinningV]) +
                                       " does not match the " + std::to_string(width) +
                                       "-pixel output (the model renders full or 2x2 modes)");
    if (registers_[regAnalogGain] > 232)
        return fail(Errc::refused, who + "ANALOG_GAIN code " +
                                       std::to_string(registers_[regAnalogGain]) +
                                       " is above the part's 232");
    const auto digital = reg16(regDigitalGain);
    if (digital < 0x0100 || digital > 0x0fff)
        return fail(Errc::refused, who + "DIGITAL_GAIN " + hex(digital, 4) +
                                       " is outside 0x0100..0x0fff");
    if (reg16(regCoarseIntegration) + 4 > reg16(regFrameLength))
        return fail(Errc::refused, who + "COARSE_INTEGRATION_TIME " +
                                       std::to_string(reg16(regCoarseIntegration)) +
                                       " exceeds FRAME_LENGTH_LINES - 4");
    return ok();
}

Result<RawFrame> Imx219Model::captureFrame()
{
    if (auto status = checkStreamingConfig(); !status)
        return fail(status.error());
    renderer_.prepare(*optics_, scene_.get(), bayer_);
    RawFrame frame;
    frame.width = optics_->width();
    frame.height = optics_->height();
    frame.bayer = bayer_;
    frame.sequence = sequence_++;
    frame.exposureUs = exposureUs();
    frame.gain = analogGain() * digitalGain();
    frame.pixels.resize(std::size_t(frame.width) * std::size_t(frame.height));
    const double relativeExposure = frame.exposureUs / referenceExposureUs;
    const SensorRenderer::RowExposure exposure = [relativeExposure](int) { return relativeExposure; };
    // Test pattern 2, colour bars: eight vertical bars alternating per CFA channel.
    const SensorRenderer::Pattern colourBars = [this, &frame](int x, int y) {
        const int channel = bayer_ ? ((y & 1) << 1 | (x & 1)) : 0;
        return (((x * 8 / frame.width) + channel) % 2) ? 0.9 : 0.1;
    };
    const bool bars = reg16(regTestPattern) == 2;
    renderer_.render(physics_, frame.sequence, exposure, frame.gain, bars ? &colourBars : nullptr,
                     frame.pixels);
    return frame;
}

bool Imx219Model::ready() const { return pins_.ready(clock_.now()); }

bool Imx219Model::i2cAddressAck(I2cMessage::Direction) { return ready(); }

Status Imx219Model::i2cWrite(std::span<const std::uint8_t> bytes)
{
    if (bytes.empty())
        return ok(); // address-only write: a probe (i2cdetect's quick write)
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
    if (pins_.setPower(level))
        resetRegisters();
}

void Imx219Model::setXclrPin(int level)
{
    if (pins_.setReset(level, clock_.now(), xclrDelay))
        resetRegisters();
}

} // namespace camhead::hal::emu
