// ADV7511 HDMI transmitter: power-up with the datasheet's fixed writes, HPD, EDID over DDC, video format and CSC.
#include "camhead/drivers/adv7511.hpp"

#include <cmath>

namespace camhead::drivers {

namespace {

struct RegValue {
    std::uint8_t reg;
    std::uint8_t value;
};

// "Fixed registers that must be set" after power-up (ADV7511 Programming
// Guide, also the Linux adv7511 driver's adv7511_fixed_registers).
constexpr RegValue fixedRegisters[] = {
    {0x98, 0x03}, {0x9a, 0xe0}, {0x9c, 0x30}, {0x9d, 0x61}, {0xa2, 0xa4},
    {0xa3, 0xa4}, {0xe0, 0xd0}, {0xf9, 0x00}, {0x55, 0x02},
};

constexpr std::uint8_t powerDownBit = 0x40;
constexpr std::uint8_t hpdSourceMask = 0xc0; // 0xd6[7:6]: 00 = HPD pin or CEC
constexpr std::uint8_t statusHotPlug = 0x40;
constexpr std::uint8_t statusMonitorSense = 0x20;
constexpr std::uint8_t cscEnable = 0x80;
constexpr std::uint8_t cscScaling4 = 0x40; // 0x18[6:5] = 10: coefficients x4 / 4096
constexpr std::uint8_t cscUpdate = 0x20;   // 0x1a[5]
constexpr std::uint8_t hdmiModeBit = 0x02; // 0xaf[1]

} // namespace

Status Adv7511::route()
{
    if (!wiring_.bus)
        return fail(Errc::invalid_argument, "adv7511: no I2C bus wired");
    if (wiring_.mux)
        return wiring_.mux->select(wiring_.muxChannel);
    return ok();
}

Result<std::uint8_t> Adv7511::read(std::uint8_t reg)
{
    if (auto routed = route(); !routed)
        return fail(routed.error());
    auto value = wiring_.bus->readReg8(wiring_.address, reg);
    if (!value)
        return fail(value.error().context("adv7511 register " + hex(reg, 2) + ": "));
    return value;
}

Status Adv7511::write(std::uint8_t reg, std::uint8_t value)
{
    if (auto routed = route(); !routed)
        return routed;
    auto status = wiring_.bus->writeReg8(wiring_.address, reg, value);
    if (!status)
        return fail(status.error().context("adv7511 register " + hex(reg, 2) + ": "));
    return ok();
}

Status Adv7511::update(std::uint8_t reg, std::uint8_t mask, std::uint8_t value)
{
    auto before = read(reg);
    if (!before)
        return fail(before.error());
    return write(reg, static_cast<std::uint8_t>((*before & ~mask) | (value & mask)));
}

Result<std::uint16_t> Adv7511::identify()
{
    auto high = read(regChipIdHigh);
    if (!high)
        return fail(high.error());
    auto low = read(regChipIdLow);
    if (!low)
        return fail(low.error());
    const std::uint16_t id = static_cast<std::uint16_t>(*high << 8 | *low);
    if (id != chipId)
        return fail(Errc::mismatch, "adv7511 at " + wiring_.bus->name() + "/" +
                                        hex(wiring_.address, 2) + ": chip id " + hex(id, 4) +
                                        ", expected " + hex(chipId, 4));
    return id;
}

Result<MonitorSense> Adv7511::sense()
{
    auto status = read(regStatus);
    if (!status)
        return fail(status.error());
    MonitorSense sense{(*status & statusHotPlug) != 0, (*status & statusMonitorSense) != 0};
    if (wiring_.hotPlug) {
        auto level = wiring_.hotPlug->get();
        if (!level)
            return fail(level.error().context("adv7511 HPD line: "));
        sense.hotPlug = sense.hotPlug && *level != 0;
    }
    return sense;
}

Status Adv7511::powerUp()
{
    auto monitor = sense();
    if (!monitor)
        return fail(monitor.error());
    if (!monitor->hotPlug)
        return fail(Errc::refused, "adv7511: no monitor (HPD low); the chip holds its "
                                   "registers in reset until one is plugged in");
    Status status = update(regPower2, hpdSourceMask, 0x00);
    if (status)
        status = update(regPower, powerDownBit, 0);
    for (const auto& fixed : fixedRegisters)
        if (status)
            status = write(fixed.reg, fixed.value);
    if (status)
        status = write(regEdidAddress, static_cast<std::uint8_t>(wiring_.edidAddress << 1));
    if (status)
        status = write(regInterruptEnable0, interruptHotPlug | interruptEdidReady);
    if (!status)
        return fail(status.error().context("adv7511 power-up: "));
    return ok();
}

Status Adv7511::powerDown() { return update(regPower, powerDownBit, powerDownBit); }

Result<std::vector<std::uint8_t>> Adv7511::readEdid()
{
    std::vector<std::uint8_t> edid;
    for (std::uint8_t segment = 0;; ++segment) {
        auto state = read(regDdcState);
        if (!state)
            return fail(state.error());
        if (segment > 0 || *state != 2) {
            // Clear EDID-ready, request the segment, wait for EDID-ready.
            if (auto s = write(regInterrupt0, interruptEdidReady); !s)
                return fail(s.error());
            if (auto s = write(regEdidSegment, segment); !s)
                return fail(s.error());
            const auto deadline = clock_.now() + edidTimeout;
            for (;;) {
                auto irq = read(regInterrupt0);
                if (!irq)
                    return fail(irq.error());
                if (*irq & interruptEdidReady)
                    break;
                if (clock_.now() >= deadline)
                    return fail(Errc::timeout, "adv7511: EDID segment " + std::to_string(segment) +
                                                   " not read over DDC within 200 ms "
                                                   "(monitor without EDID, or DDC lines broken?)");
                clock_.sleepFor(std::chrono::milliseconds(5));
            }
        }
        std::vector<std::uint8_t> block(256);
        for (std::size_t offset = 0; offset < block.size(); offset += 64) {
            const std::uint8_t start = static_cast<std::uint8_t>(offset);
            auto status = wiring_.bus->writeRead(
                wiring_.edidAddress, std::span(&start, 1),
                std::span(block).subspan(offset, 64));
            if (!status)
                return fail(status.error().context("adv7511 EDID map " +
                                                   hex(wiring_.edidAddress, 2) + ": "));
        }
        edid.insert(edid.end(), block.begin(), block.end());
        const std::size_t blocks = 1 + static_cast<std::size_t>(edid[0x7e]);
        if (edid.size() >= blocks * 128) {
            edid.resize(blocks * 128);
            return edid;
        }
        if (segment == 127)
            return fail(Errc::parse, "adv7511: EDID extension count runs past 128 segments");
    }
}

std::array<std::uint16_t, 12> Adv7511::ycbcr709ToRgbCoefficients()
{
    // BT.709: Kr 0.2126, Kb 0.0722; limited range Y 16..235, C 16..240.
    constexpr double kr = 0.2126, kb = 0.0722, kg = 1.0 - kr - kb;
    constexpr double y = 255.0 / 219.0, c = 255.0 / 224.0;
    const double crR = 2 * (1 - kr) * c;
    const double cbB = 2 * (1 - kb) * c;
    const double cbG = -2 * (1 - kb) * kb / kg * c;
    const double crG = -2 * (1 - kr) * kr / kg * c;
    // Rows R, G, B over inputs (Cr, Y, Cb); 12-bit data, offsets / scaling 4.
    const double rows[3][3] = {{crR, y, 0.0}, {crG, y, cbG}, {0.0, y, cbB}};
    std::array<std::uint16_t, 12> out{};
    for (std::size_t r = 0; r < 3; ++r) {
        const double offset =
            -(rows[r][0] * 128 * 16 + rows[r][1] * 16 * 16 + rows[r][2] * 128 * 16) / 4.0;
        const double values[4] = {rows[r][0] * 1024, rows[r][1] * 1024, rows[r][2] * 1024, offset};
        for (std::size_t k = 0; k < 4; ++k) {
            const long v = std::lround(values[k]);
            out[r * 4 + k] = static_cast<std::uint16_t>(v & 0x1fff);
        }
    }
    return out;
}

Status Adv7511::configureVideo(const Adv7511Video& video)
{
    const bool ycbcr = video.input == Adv7511Video::Input::ycbcr422;
    // 0x15[3:0] input id: 0 = 4:4:4 separate syncs, 1 = YCbCr 4:2:2 separate syncs.
    Status status = update(regInputId, 0x0f, ycbcr ? 0x01 : 0x00);
    // 0x16: [7] 4:4:4 out, [5:4] 8-bit, [3:2] style 1 (10b), [0] RGB out.
    if (status)
        status = update(regVideoInput1, 0xbf, 0x30 | (ycbcr ? 0x08 : 0x00));
    // 0x17: [6] vsync, [5] hsync polarity inversion (0: pass), [1] 16:9.
    if (status)
        status = update(regVideoInput2, 0x62, video.aspect16x9 ? 0x02 : 0x00);
    if (status && ycbcr) {
        const auto coefficients = ycbcr709ToRgbCoefficients();
        status = update(0x1a, cscUpdate, cscUpdate);
        for (std::size_t i = 0; i < coefficients.size() && status; ++i) {
            std::uint8_t high = static_cast<std::uint8_t>((coefficients[i] >> 8) & 0x1f);
            if (i == 0)
                high |= cscEnable | cscScaling4;
            if (i == 1)
                high |= cscUpdate;
            status = write(static_cast<std::uint8_t>(regCscBase + 2 * i), high);
            if (status)
                status = write(static_cast<std::uint8_t>(regCscBase + 2 * i + 1),
                               static_cast<std::uint8_t>(coefficients[i] & 0xff));
        }
        if (status)
            status = update(0x1a, cscUpdate, 0);
    } else if (status) {
        status = update(regCscBase, cscEnable, 0);
    }
    if (status)
        status = update(regHdmiConfig, hdmiModeBit, video.hdmi ? hdmiModeBit : 0);
    if (!status)
        return fail(status.error().context("adv7511 video format: "));
    return ok();
}

Result<bool> Adv7511::takeHotPlugEvent()
{
    auto irq = read(regInterrupt0);
    if (!irq)
        return fail(irq.error());
    if (!(*irq & interruptHotPlug))
        return false;
    if (auto s = write(regInterrupt0, interruptHotPlug); !s)
        return fail(s.error());
    return true;
}

} // namespace camhead::drivers
