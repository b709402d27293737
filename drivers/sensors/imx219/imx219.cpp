// IMX219 power sequencing and identification over I2C.
#include "camhead/drivers/imx219.hpp"

#include "camhead/drivers/register_sequence.hpp"

#include <algorithm>
#include <cmath>

namespace camhead::drivers {

Status Imx219::route()
{
    if (!wiring_.bus)
        return fail(Errc::invalid_argument, "imx219: no I2C bus wired");
    if (wiring_.mux)
        return wiring_.mux->select(wiring_.muxChannel);
    return ok();
}

Status Imx219::enableSupplies()
{
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(0); !s)
            return s;
    if (wiring_.power)
        return wiring_.power->set(1);
    return ok();
}

Status Imx219::releaseReset()
{
    if (wiring_.xclr)
        return wiring_.xclr->set(1);
    return ok();
}

Status Imx219::powerUp()
{
    if (auto s = enableSupplies(); !s)
        return s;
    clock_.sleepFor(supplySettle);
    if (auto s = releaseReset(); !s)
        return s;
    clock_.sleepFor(xclrStartup);
    return ok();
}

Status Imx219::powerDown()
{
    if (wiring_.xclr)
        if (auto s = wiring_.xclr->set(0); !s)
            return s;
    if (wiring_.power)
        return wiring_.power->set(0);
    return ok();
}

Result<std::uint16_t> Imx219::identify()
{
    if (auto s = route(); !s)
        return fail(s.error());
    auto id = wiring_.bus->readReg16(wiring_.address, regChipId, 2);
    if (!id)
        return fail(Error(id.error()).context("imx219 at " + hex(wiring_.address, 2)));
    if (*id != chipId)
        return fail(Errc::mismatch, "imx219 at " + hex(wiring_.address, 2) + ": chip id " +
                                        hex(*id, 4) + ", expected " + hex(chipId, 4));
    return static_cast<std::uint16_t>(*id);
}

namespace {

// Register addresses (IMX219 datasheet / Linux imx219.c names).
constexpr std::uint16_t regModeSelect = 0x0100;
constexpr std::uint16_t regAnalogGain = 0x0157;
constexpr std::uint16_t regDigitalGain = 0x0158;
constexpr std::uint16_t regCoarseIntegration = 0x015a;
constexpr std::uint16_t regFrameLength = 0x0160;
constexpr std::uint16_t regLineLength = 0x0162;
constexpr std::uint16_t regXAddrStart = 0x0164;
constexpr std::uint16_t regXAddrEnd = 0x0166;
constexpr std::uint16_t regYAddrStart = 0x0168;
constexpr std::uint16_t regYAddrEnd = 0x016a;
constexpr std::uint16_t regXOutputSize = 0x016c;
constexpr std::uint16_t regYOutputSize = 0x016e;
constexpr std::uint16_t regBinningH = 0x0174;
constexpr std::uint16_t regBinningV = 0x0175;
constexpr std::uint16_t regCsiDataFormat = 0x018c;
constexpr std::uint16_t regTestPattern = 0x0600;
constexpr int pixelArrayWidth = 3280;
constexpr int pixelArrayHeight = 2464;

} // namespace

Status Imx219::configure(const Imx219Mode& mode)
{
    if (auto s = route(); !s)
        return s;
    const int scale = mode.binning2x2 ? 2 : 1;
    if (mode.width * scale > pixelArrayWidth || mode.height * scale > pixelArrayHeight ||
        mode.width <= 0 || mode.height <= 0)
        return fail(Errc::invalid_argument, "imx219: mode " + std::to_string(mode.width) + "x" +
                                                std::to_string(mode.height) +
                                                " does not fit the 3280x2464 array");
    // Centred crop of the array, read out (binned) to the output size.
    const int cropW = mode.width * scale, cropH = mode.height * scale;
    const int x0 = (pixelArrayWidth - cropW) / 2, y0 = (pixelArrayHeight - cropH) / 2;
    RegisterSequence seq(*wiring_.bus, wiring_.address, "imx219");
    seq.write8(regModeSelect, 0);
    seq.write16(regFrameLength, mode.frameLengthLines);
    seq.write16(regLineLength, mode.lineLengthPck);
    seq.write16(regXAddrStart, std::uint16_t(x0));
    seq.write16(regXAddrEnd, std::uint16_t(x0 + cropW - 1));
    seq.write16(regYAddrStart, std::uint16_t(y0));
    seq.write16(regYAddrEnd, std::uint16_t(y0 + cropH - 1));
    seq.write16(regXOutputSize, std::uint16_t(mode.width));
    seq.write16(regYOutputSize, std::uint16_t(mode.height));
    seq.write8(regBinningH, mode.binning2x2 ? 1 : 0);
    seq.write8(regBinningV, mode.binning2x2 ? 1 : 0);
    seq.write16(regCsiDataFormat, 0x0a0a); // RAW10
    if (auto s = seq.status(); !s)
        return s;
    mode_ = mode;
    return ok();
}

Result<double> Imx219::setExposureUs(double microseconds)
{
    if (!std::isfinite(microseconds))
        return fail(Errc::invalid_argument, "imx219: exposure is not a number");
    const double lines = std::clamp(std::round(microseconds / lineTimeUs()), 1.0,
                                    double(mode_.frameLengthLines - 4));
    if (auto s = route(); !s)
        return fail(s.error());
    RegisterSequence seq(*wiring_.bus, wiring_.address, "imx219");
    seq.write16(regCoarseIntegration, std::uint16_t(lines));
    if (auto s = seq.status(); !s)
        return fail(s.error());
    return lines * lineTimeUs();
}

Result<double> Imx219::setGain(double gain)
{
    if (!std::isfinite(gain))
        return fail(Errc::invalid_argument, "imx219: gain is not a number");
    gain = std::clamp(gain, 1.0, maxAnalogGain * maxDigitalGain);
    const double analog = std::min(gain, maxAnalogGain);
    const int code = std::clamp(int(std::lround(256.0 - 256.0 / analog)), 0, 232);
    const double analogSet = 256.0 / (256.0 - code);
    const int digital = std::clamp(int(std::lround(gain / analogSet * 256.0)), 0x100, 0xfff);
    if (auto s = route(); !s)
        return fail(s.error());
    RegisterSequence seq(*wiring_.bus, wiring_.address, "imx219");
    seq.write8(regAnalogGain, std::uint8_t(code));
    seq.write16(regDigitalGain, std::uint16_t(digital));
    if (auto s = seq.status(); !s)
        return fail(s.error());
    return analogSet * digital / 256.0;
}

Status Imx219::setStreaming(bool on)
{
    if (auto s = route(); !s)
        return s;
    RegisterSequence seq(*wiring_.bus, wiring_.address, "imx219");
    seq.write8(regModeSelect, on ? 1 : 0);
    return seq.status();
}

Status Imx219::setTestPattern(std::uint16_t pattern)
{
    if (auto s = route(); !s)
        return s;
    RegisterSequence seq(*wiring_.bus, wiring_.address, "imx219");
    seq.write16(regTestPattern, pattern);
    return seq.status();
}

} // namespace camhead::drivers
