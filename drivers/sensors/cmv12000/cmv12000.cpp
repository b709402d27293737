// CMV12000 control over SPI: 3-byte register accesses, power sequence, mode and exposure.
#include "camhead/drivers/cmv12000.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace camhead::drivers {

namespace {

constexpr std::uint8_t writeBit = 0x80;
constexpr std::uint8_t addressMask = 0x7f;

std::string where(std::uint8_t reg)
{
    return "cmv12000: register " + std::to_string(reg);
}

} // namespace

Status Cmv12000::ready() const
{
    if (!wiring_.spi)
        return fail(Errc::invalid_argument, "cmv12000: no SPI device wired");
    return ok();
}

Result<std::uint16_t> Cmv12000::readRegister(std::uint8_t reg)
{
    if (auto s = ready(); !s)
        return fail(s.error());
    const std::array<std::uint8_t, 3> tx{static_cast<std::uint8_t>(reg & addressMask), 0, 0};
    std::array<std::uint8_t, 3> rx{};
    if (auto s = wiring_.spi->transfer(tx, rx); !s)
        return fail(Error(s.error()).context(where(reg) + ": read failed"));
    return static_cast<std::uint16_t>(rx[1] << 8 | rx[2]);
}

Status Cmv12000::writeRegister(std::uint8_t reg, std::uint16_t value)
{
    if (auto s = ready(); !s)
        return s;
    const std::array<std::uint8_t, 3> tx{static_cast<std::uint8_t>(writeBit | (reg & addressMask)),
                                         static_cast<std::uint8_t>(value >> 8),
                                         static_cast<std::uint8_t>(value)};
    std::array<std::uint8_t, 3> rx{};
    if (auto s = wiring_.spi->transfer(tx, rx); !s)
        return fail(
            Error(s.error()).context(where(reg) + ": write of " + hex(value, 4) + " failed"));
    return ok();
}

Status
Cmv12000::writeRegisters(std::initializer_list<std::pair<std::uint8_t, std::uint16_t>> writes)
{
    for (const auto& [reg, value] : writes)
        if (auto s = writeRegister(reg, value); !s)
            return s;
    return ok();
}

Status Cmv12000::powerUp()
{
    if (wiring_.reset)
        if (auto s = wiring_.reset->set(0); !s)
            return s;
    if (wiring_.frameRequest)
        if (auto s = wiring_.frameRequest->set(0); !s)
            return s;
    if (wiring_.power)
        if (auto s = wiring_.power->set(1); !s)
            return s;
    clock_.sleepFor(supplySettle);
    if (wiring_.reset)
        if (auto s = wiring_.reset->set(1); !s)
            return s;
    clock_.sleepFor(resetStartup);
    configured_ = false;
    return ok();
}

Status Cmv12000::powerDown()
{
    configured_ = false;
    if (wiring_.reset)
        if (auto s = wiring_.reset->set(0); !s)
            return s;
    if (wiring_.power)
        return wiring_.power->set(0);
    return ok();
}

Status Cmv12000::probe()
{
    auto pattern = readRegister(regTrainingPattern);
    if (!pattern)
        return fail(pattern.error());
    if (*pattern == 0xffff)
        return fail(Errc::device_gone, "cmv12000: no answer on SPI (MISO reads all ones; "
                                       "unpowered, held in reset or absent)");
    if ((*pattern & 0x0fffu) != trainingPatternReset)
        return fail(Errc::mismatch, "cmv12000: Training_pattern reads " + hex(*pattern, 4) +
                                        " after power-up, expected " +
                                        hex(trainingPatternReset, 4) + " (not a CMV12000?)");
    return ok();
}

Status Cmv12000::configure(const Cmv12000Mode& mode)
{
    if (mode.lines <= 0 || mode.lines > 3072 || mode.lines % 2)
        return fail(Errc::invalid_argument, "cmv12000: " + std::to_string(mode.lines) +
                                                " lines is not an even count in 2..3072");
    std::uint16_t bitMode = 0;
    switch (mode.bits) {
    case 12: bitMode = 0; break;
    case 10: bitMode = 1; break;
    case 8: bitMode = 2; break;
    default:
        return fail(Errc::invalid_argument,
                    "cmv12000: " + std::to_string(mode.bits) + "-bit output is not 12, 10 or 8");
    }
    auto s = writeRegisters({
        {regNumberLines, static_cast<std::uint16_t>(mode.lines)},
        {regBitMode, bitMode},
        {regNumberSlopes, 1}, // single slope: linear response
        {regExposureMode, static_cast<std::uint16_t>(mode.dualExposure ? 2 : 0)}, // internal
    });
    if (!s)
        return s;
    auto setting1 = readRegister(regSetting1);
    if (!setting1)
        return fail(setting1.error());
    auto setting4 = readRegister(regSetting4);
    if (!setting4)
        return fail(setting4.error());
    setting1_ = *setting1;
    setting4_ = *setting4;
    mode_ = mode;
    configured_ = true;
    return ok();
}

double Cmv12000::exposureUsFor(std::uint32_t expTime) const
{
    const double fotOverlap = 34.0 * (setting1_ & 0xffu) + 1;
    const double words = (double(expTime) - 1) * (setting4_ + 1) + fotOverlap;
    return words * mode_.bits / lvdsHz * 1e6;
}

Result<double> Cmv12000::setExposure(std::uint8_t reg, double microseconds)
{
    if (!std::isfinite(microseconds))
        return fail(Errc::invalid_argument, "cmv12000: exposure is not a number");
    if (!configured_)
        return fail(Errc::refused, "cmv12000: exposure set before configure()");
    const double words = microseconds * 1e-6 * lvdsHz / mode_.bits;
    const double fotOverlap = 34.0 * (setting1_ & 0xffu) + 1;
    const double steps = std::round((words - fotOverlap) / (setting4_ + 1)) + 1;
    const auto expTime = static_cast<std::uint32_t>(std::clamp(steps, 1.0, double(maxExpTime)));
    auto s = writeRegisters(
        {{reg, static_cast<std::uint16_t>(expTime & 0xffff)},
         {static_cast<std::uint8_t>(reg + 1), static_cast<std::uint16_t>(expTime >> 16)}});
    if (!s)
        return fail(s.error());
    return exposureUsFor(expTime);
}

Result<double> Cmv12000::setExposureUs(double microseconds)
{
    return setExposure(regExpTime, microseconds);
}

Result<double> Cmv12000::setExposure2Us(double microseconds)
{
    return setExposure(regExpTime2, microseconds);
}

Result<double> Cmv12000::setGain(double gain)
{
    if (!std::isfinite(gain))
        return fail(Errc::invalid_argument, "cmv12000: gain is not a number");
    // PGA_gain codes of the documented steps 1x, 2x, 3x, 4x.
    constexpr std::array<std::uint16_t, 4> codes{0, 1, 3, 7};
    const int step = static_cast<int>(std::lround(std::clamp(gain, 1.0, maxGain)));
    if (auto s = writeRegister(regPgaGain, codes[std::size_t(step - 1)]); !s)
        return fail(s.error());
    return double(step);
}

Status Cmv12000::setTrainingPattern(std::uint16_t pattern)
{
    if (pattern > 0x0fff)
        return fail(Errc::invalid_argument,
                    "cmv12000: training pattern " + hex(pattern, 4) + " does not fit 12 bits");
    auto current = readRegister(regTrainingPattern);
    if (!current)
        return fail(current.error());
    // Keep Black_col_en (bit 15).
    return writeRegister(regTrainingPattern,
                         static_cast<std::uint16_t>((*current & 0x8000u) | pattern));
}

Status Cmv12000::requestFrames(std::uint16_t frames)
{
    if (!configured_)
        return fail(Errc::refused, "cmv12000: frames requested before configure()");
    if (!wiring_.frameRequest)
        return fail(Errc::invalid_argument, "cmv12000: no FRAME_REQ line wired");
    if (auto s = writeRegister(regNumberFrames, frames); !s)
        return s;
    if (auto s = wiring_.frameRequest->set(1); !s)
        return s;
    return wiring_.frameRequest->set(0);
}

Result<std::uint16_t> Cmv12000::temperatureCode()
{
    return readRegister(regTemperature);
}

} // namespace camhead::drivers
