// CMV12000-like sensor model: SPI register accesses, pins, exposure and rendering.
#include "camhead/hal/emu/cmv12000_model.hpp"

#include <algorithm>

namespace camhead::hal::emu {

Cmv12000Model::Cmv12000Model(std::string name, VirtualClock& clock, ArrayGeometry array)
    : name_(std::move(name)), clock_(clock), array_(array)
{
    resetRegisters();
}

void Cmv12000Model::resetRegisters()
{
    const std::uint16_t temperature = registers_[regTemperature];
    registers_.fill(0);
    // Power-on values of the registers the model interprets.
    registers_[regNumberLines] = static_cast<std::uint16_t>(array_.rows);
    registers_[67] = 1; // Sub_step
    registers_[regExpTime] = 1536;
    registers_[regExpTime2] = 1536;
    registers_[regNumberSlopes] = 1;
    registers_[regNumberFrames] = 1;
    registers_[regSetting1] = 1822; // FOT length 7, FOT overlap 30
    registers_[regSetting4] = 257;
    registers_[regTrainingPattern] = 85; // 0x055
    registers_[regAdcRange] = adcRangeModelled;
    registers_[regDigitalGain] = 1;
    registers_[regBitMode] = 1; // 10-bit
    registers_[regTemperature] = temperature;
    framesPending_ = 0;
}

bool Cmv12000Model::ready() const
{
    return pins_.ready(clock_.now());
}

Status Cmv12000Model::spiCheckConfig(const SpiConfig& config)
{
    if (config.mode != 0)
        return fail(Errc::refused,
                    "SPI mode " + std::to_string(config.mode) + " is not modelled (mode 0 only)");
    if (config.bitsPerWord != 8)
        return fail(Errc::refused, std::to_string(config.bitsPerWord) +
                                       "-bit words are not modelled (8-bit bytes only)");
    return ok();
}

Status Cmv12000Model::spiTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx)
{
    std::fill(rx.begin(), rx.end(), std::uint8_t{0xff}); // MISO floats unless driven
    if (tx.size() % 3 != 0)
        return fail(Errc::refused, "a transfer of " + std::to_string(tx.size()) +
                                       " bytes is not whole 3-byte register accesses");
    for (std::size_t at = 0; at < tx.size(); at += 3)
        if (auto s = access(tx.subspan(at, 3), rx.subspan(at, 3)); !s)
            return s;
    return ok();
}

Status Cmv12000Model::access(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx)
{
    const bool write = (tx[0] & 0x80u) != 0;
    const std::uint8_t address = tx[0] & 0x7fu;
    if (!ready()) {
        if (!write)
            return ok(); // nobody drives MISO: the master reads 0xffff
        return fail(Errc::refused, "write of register " + std::to_string(address) + " while " +
                                       pins_.notReady());
    }
    if (!write) {
        const std::uint16_t value = registers_[address];
        rx[0] = 0;
        rx[1] = static_cast<std::uint8_t>(value >> 8);
        rx[2] = static_cast<std::uint8_t>(value);
        return ok();
    }
    if (address == regTemperature)
        return fail(Errc::refused, "register 127 (temperature) is read-only");
    registers_[address] = static_cast<std::uint16_t>(tx[1] << 8 | tx[2]);
    return ok();
}

void Cmv12000Model::setPowerPin(int level)
{
    if (pins_.setPower(level))
        resetRegisters();
}

void Cmv12000Model::setResetPin(int level)
{
    if (pins_.setReset(level, clock_.now(), resetDelay))
        resetRegisters();
}

void Cmv12000Model::setFrameRequestPin(int level)
{
    const bool high = level != 0;
    if (high && !frameRequestHigh_ && ready())
        framesPending_ += registers_[regNumberFrames];
    frameRequestHigh_ = high;
}

unsigned Cmv12000Model::bitDepth() const
{
    switch (registers_[regBitMode] & 3u) {
    case 0: return 12;
    case 1: return 10;
    case 2: return 8;
    default: return 0;
    }
}

double Cmv12000Model::exposureUs(std::uint8_t reg) const
{
    const double expTime =
        double(std::uint32_t(registers_[reg + 1] & 0xffu) << 16 | registers_[reg]);
    const double fotOverlap = 34.0 * (registers_[regSetting1] & 0xffu) + 1;
    const double words = (expTime - 1) * (registers_[regSetting4] + 1) + fotOverlap;
    return words * bitDepth() / lvdsHz * 1e6;
}

double Cmv12000Model::analogGain() const
{
    const unsigned code = registers_[regPgaGain] & 7u;
    const double divide = (registers_[regPgaGain] & 8u) ? 3.0 : 1.0;
    switch (code) {
    case 0: return 1.0 / divide;
    case 1: return 2.0 / divide;
    case 3: return 3.0 / divide;
    case 7: return 4.0 / divide;
    default: return 0.0;
    }
}

Nanos Cmv12000Model::frameTime() const
{
    // 64 outputs read two rows per line time; the frame overhead time follows
    // the exposure; the next exposure overlaps the readout.
    const double wordUs = bitDepth() / lvdsHz * 1e6;
    const double lineUs = (registers_[regSetting4] + 1) * wordUs;
    const double readoutUs = registers_[regNumberLines] / 2.0 * lineUs;
    const double fotUs = ((registers_[regSetting1] >> 8) + 2) * lineUs;
    const double exposure = std::max(exposureUs(), dualExposure() ? exposure2Us() : 0.0);
    return Nanos(static_cast<std::int64_t>((std::max(readoutUs, exposure) + fotUs) * 1e3));
}

Result<std::uint16_t> Cmv12000Model::idleWord() const
{
    if (!ready())
        return fail(Errc::refused, modelName() + ": no LVDS output while " +
                                       pins_.notReady());
    const unsigned bits = bitDepth() ? bitDepth() : 12;
    return static_cast<std::uint16_t>(registers_[regTrainingPattern] & 0x0fffu &
                                      ((1u << bits) - 1));
}

Status Cmv12000Model::checkFrameConfig() const
{
    const std::string who = modelName() + ": ";
    if (!ready())
        return fail(Errc::refused, who + "frame requested while " +
                                       pins_.notReady());
    if (framesPending_ == 0)
        return fail(Errc::refused, who + "no frame requested (FRAME_REQ has not risen since the "
                                         "last Number_frames frames)");
    if (!optics_)
        return fail(Errc::refused, who + "no calibrated optics attached");
    if (optics_->width() != array_.columns || optics_->height() > array_.rows)
        return fail(Errc::refused, who + "calibration " + std::to_string(optics_->width()) + "x" +
                                       std::to_string(optics_->height()) + " does not fit the " +
                                       std::to_string(array_.columns) + "-column array");
    if (registers_[regNumberLines] != optics_->height())
        return fail(Errc::refused, who + "Number_lines " +
                                       std::to_string(registers_[regNumberLines]) +
                                       " is not the calibrated " +
                                       std::to_string(optics_->height()) + "-line mode");
    if (registers_[regImageMode] & 6u)
        return fail(Errc::refused, who + "subsampling and binning (register 68 bits 1-2) are not "
                                         "modelled");
    if (registers_[regExposureMode] & 1u)
        return fail(Errc::refused, who + "external exposure (Exp_ext) is not modelled");
    if (registers_[regNumberSlopes] != 1)
        return fail(Errc::refused, who + "Number_slopes " +
                                       std::to_string(registers_[regNumberSlopes]) +
                                       " (multi-slope) is not modelled");
    if (bitDepth() == 0)
        return fail(Errc::refused, who + "Bit_mode 3 is reserved");
    if (analogGain() == 0.0)
        return fail(Errc::refused, who + "PGA_gain code " +
                                       std::to_string(registers_[regPgaGain] & 7u) +
                                       " is not one of the documented 0, 1, 3, 7");
    if ((registers_[regAdcRange] & 0x3ffu) != adcRangeModelled)
        return fail(Errc::refused, who + "ADC_range " + hex(registers_[regAdcRange], 4) +
                                       " is not modelled (only " + hex(adcRangeModelled, 4) + ")");
    const auto expTime = [this](std::uint8_t reg) {
        return std::uint32_t(registers_[reg + 1] & 0xffu) << 16 | registers_[reg];
    };
    if (expTime(regExpTime) == 0 || (dualExposure() && expTime(regExpTime2) == 0))
        return fail(Errc::refused, who + "Exp_time 0 is below the minimum of 1");
    return ok();
}

Result<RawFrame> Cmv12000Model::captureFrame()
{
    if (auto status = checkFrameConfig(); !status)
        return fail(status.error());
    --framesPending_;
    renderer_.prepare(*optics_, scene_.get(), bayer_);
    RawFrame frame;
    frame.width = optics_->width();
    frame.height = optics_->height();
    frame.bayer = bayer_;
    frame.sequence = sequence_++;
    frame.exposureUs = exposureUs();
    frame.gain = analogGain();
    frame.pixels.resize(std::size_t(frame.width) * std::size_t(frame.height));

    // The ADC depth follows Bit_mode; the black level scales with it.
    SensorPhysics physics = physics_;
    const unsigned bits = bitDepth();
    physics.blackLevel = bits >= physics_.adcBits
                             ? physics_.blackLevel << (bits - physics_.adcBits)
                             : physics_.blackLevel >> (physics_.adcBits - bits);
    physics.adcBits = bits;
    const double first = exposureUs() / referenceExposureUs;
    const double second = dualExposure() ? exposure2Us() / referenceExposureUs : first;
    // Dual exposure alternates pairs of rows, so a Bayer quad shares one exposure.
    const SensorRenderer::RowExposure exposure = [first, second](int row) {
        return (row >> 1) & 1 ? second : first;
    };
    renderer_.render(physics, frame.sequence, exposure, frame.gain, nullptr, frame.pixels);
    return frame;
}

} // namespace camhead::hal::emu
