// The fault registry: one table for camheadd --inject and camhead-diag --emu-fault.
#include "camhead/platform/faults.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <optional>

namespace camhead::platform {

namespace {

using Kind = EmuFault::Kind;

constexpr std::array kinds = {
    FaultKindInfo{Kind::sensorNack, "sensor-nack", "sensor-nack:CAM",
                  "the sensor does not acknowledge at probe (comes up absent);\n"
                  "v4l2 slot: no video node",
                  "emulated head: I2C hook on the sensor (v4l2: the camera is not built)"},
    FaultKindInfo{Kind::sensorDie, "sensor-die", "sensor-die:CAM@FRAME",
                  "the sensor stops answering and sending frames at FRAME;\n"
                  "it is marked failed and the LUT rebuilt without it;\n"
                  "v4l2 slot: the device is unplugged at FRAME",
                  "emulated head: I2C hook and frame delivery (v4l2: the camera unplugs)"},
    FaultKindInfo{Kind::i2cStuck, "i2c-stuck", "i2c-stuck:BUS@FRAME",
                  "a device holds SDA low on BUS from FRAME; recovered by\n"
                  "clocking SCL through the recovery GPIO, retried with backoff",
                  "emulated head: I2C hooks on the bus's sensors, GPIO listener"},
    FaultKindInfo{Kind::lutCrc, "lut-crc", "lut-crc",
                  "the first LUT upload is corrupted; the CRC check reloads it\n"
                  "(selftest: one bit flips right after its upload)",
                  "emulated head: DDR at the first frame; camhead-diag selftest: after upload"},
    FaultKindInfo{Kind::frameTimeout, "frame-timeout", "frame-timeout:CAM@FRAME",
                  "the receiver of CAM loses FRAME; its receive path restarts;\n"
                  "v4l2 slot: the wait for FRAME runs out (the last frame is\n"
                  "stitched again)",
                  "emulated head: frame delivery (v4l2: the camera stalls)"},
    FaultKindInfo{Kind::designMismatch, "design-mismatch", "design-mismatch",
                  "the PL reports another design id; bring-up is refused",
                  "emulated head: sysid model"},
    FaultKindInfo{Kind::sensorCorrupt, "sensor-corrupt", "sensor-corrupt:CAM",
                  "reads from the sensor come back inverted (writes still land)",
                  "emulated head: I2C hook on the sensor (PL-received slots)"},
    FaultKindInfo{Kind::muxStuck, "mux-stuck", "mux-stuck:MUX",
                  "the I2C switch MUX holds SDA low when it is addressed",
                  "emulated head: I2C hook on the switch"},
    FaultKindInfo{Kind::hwSet, "hw-set", "hw-set:IP.REG=V",
                  "the hardware side sets a register to V, whatever its access",
                  "emulated head: IP model"},
    FaultKindInfo{Kind::stuckLow, "stuck-low", "stuck-low:IP.REG:MASK",
                  "the MASK bits of the register always read 0",
                  "emulated head: MMIO window"},
    FaultKindInfo{Kind::ignoreWrites, "ignore-writes", "ignore-writes:IP.REG",
                  "writes to the register are lost",
                  "emulated head: MMIO window"},
};

constexpr std::array aliases = {
    FaultAlias{"bus-stuck", "mux-stuck"},
    FaultAlias{"lut-corrupt", "lut-crc"},
};

// Decimal (or 0x hex with `anyBase`), at most `max`.
std::optional<std::uint64_t> number(const std::string& text, std::uint64_t max, bool anyBase = false)
{
    if (text.empty() || text[0] == '-' || text[0] == '+' || text[0] == ' ')
        return std::nullopt;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text.c_str(), &end, anyBase ? 0 : 10);
    if (*end || v > max)
        return std::nullopt;
    return v;
}

} // namespace

std::span<const FaultKindInfo> faultKinds() { return kinds; }

std::span<const FaultAlias> faultAliases() { return aliases; }

const FaultKindInfo* findFaultKind(std::string_view name)
{
    for (const auto& k : kinds)
        if (k.name == name)
            return &k;
    return nullptr;
}

const FaultKindInfo& faultKind(EmuFault::Kind kind)
{
    return *std::find_if(kinds.begin(), kinds.end(), [kind](const auto& k) { return k.kind == kind; });
}

std::string faultHelp()
{
    std::string out;
    for (const auto& k : kinds) {
        std::string line = "  " + std::string(k.syntax);
        line.resize(std::max<std::size_t>(line.size() + 2, 27), ' ');
        std::string_view help = k.help;
        for (bool first = true; !help.empty(); first = false) {
            const auto nl = help.find('\n');
            out += (first ? line : std::string(27, ' ')) + std::string(help.substr(0, nl)) + "\n";
            help = nl == std::string_view::npos ? std::string_view() : help.substr(nl + 1);
        }
    }
    std::string old;
    for (const auto& a : aliases)
        old += (old.empty() ? "" : ", ") + std::string(a.old) + " = " + std::string(a.name);
    return out + "Deprecated names (accepted with a warning): " + old + "\n";
}

std::string faultNames()
{
    std::string names;
    for (const auto& k : kinds)
        names += (names.empty() ? "" : ", ") + std::string(k.name);
    return names;
}

std::string deprecationWarning(const EmuFault& fault)
{
    if (fault.deprecated.empty())
        return {};
    return fault.deprecated + " is deprecated; use " + std::string(faultKind(fault.kind).name);
}

Result<EmuFault> parseFault(std::string_view text)
{
    EmuFault fault;
    fault.spec = std::string(text);
    const auto colon = text.find(':');
    std::string name(text.substr(0, colon));
    const std::string arg = colon == std::string_view::npos ? "" : std::string(text.substr(colon + 1));
    for (const auto& a : aliases)
        if (a.old == name) {
            fault.deprecated = name;
            name = std::string(a.name);
        }
    const auto* info = findFaultKind(name);
    if (!info)
        return fail(Errc::invalid_argument,
                    "'" + fault.spec + "': unknown fault (" + faultNames() + ")");
    fault.kind = info->kind;
    auto bad = [&] {
        return fail(Errc::invalid_argument, "'" + fault.spec + "': " + name + " takes " +
                                                (info->syntax == info->name ? std::string("no argument")
                                                                            : std::string(info->syntax)));
    };
    // "WHAT@FRAME" into what and frame (frame >= 1).
    auto at = [&](std::string& what) {
        const auto sign = arg.find('@');
        if (sign == std::string::npos)
            return false;
        what = arg.substr(0, sign);
        const auto frame = number(arg.substr(sign + 1), 1'000'000'000);
        fault.frame = frame.value_or(0);
        return frame && *frame >= 1 && !what.empty();
    };
    auto camera = [&](const std::string& slotText) {
        const auto slot = number(slotText, 1'000'000'000);
        fault.camera = int(slot.value_or(0));
        return slot.has_value();
    };
    // "IP.REG<sep>VALUE" into target and value.
    auto registerValue = [&](char sep) {
        const auto where = arg.rfind(sep);
        if (where == std::string::npos)
            return false;
        const auto value = number(arg.substr(where + 1), 0xffffffffu, true);
        fault.target = arg.substr(0, where);
        fault.value = std::uint32_t(value.value_or(0));
        return value && !fault.target.empty();
    };
    std::string what;
    switch (fault.kind) {
    case Kind::sensorNack:
    case Kind::sensorCorrupt:
        if (!camera(arg))
            return bad();
        break;
    case Kind::sensorDie:
    case Kind::frameTimeout:
        if (!at(what) || !camera(what))
            return bad();
        break;
    case Kind::i2cStuck:
        if (!at(fault.bus))
            return bad();
        break;
    case Kind::lutCrc:
    case Kind::designMismatch:
        if (colon != std::string_view::npos)
            return bad();
        break;
    case Kind::muxStuck:
        fault.target = arg;
        if (arg.empty())
            return bad();
        break;
    case Kind::hwSet:
        if (!registerValue('='))
            return bad();
        break;
    case Kind::stuckLow:
        if (!registerValue(':'))
            return bad();
        break;
    case Kind::ignoreWrites:
        fault.target = arg;
        if (arg.empty())
            return bad();
        break;
    }
    return fault;
}

Result<EmuFault> parseFault(std::string_view spec, const board::Board& board, const regs::Design& design)
{
    auto fault = parseFault(spec);
    if (!fault)
        return fault;
    if (auto s = checkFault(*fault, board, design); !s)
        return fail(s.error());
    return fault;
}

Status checkFault(const EmuFault& fault, const board::Board& board, const regs::Design& design)
{
    switch (fault.kind) {
    case Kind::sensorNack:
    case Kind::sensorCorrupt:
    case Kind::sensorDie:
    case Kind::frameTimeout:
        if (std::none_of(board.sensors.begin(), board.sensors.end(),
                         [&](const board::SensorSlot& slot) { return slot.slot == fault.camera; }))
            return fail(Errc::invalid_argument, fault.spec + ": no camera slot " + std::to_string(fault.camera) +
                                                    " on board " + board.name);
        break;
    case Kind::i2cStuck:
        if (std::none_of(board.i2cBuses.begin(), board.i2cBuses.end(),
                         [&](const board::I2cBusDesc& bus) { return bus.name == fault.bus; }))
            return fail(Errc::invalid_argument, fault.spec + ": no I2C bus " + fault.bus + " on board " + board.name);
        break;
    case Kind::muxStuck:
        if (!board.findMux(fault.target))
            return fail(Errc::invalid_argument,
                        fault.spec + ": no I2C switch " + fault.target + " on board " + board.name);
        break;
    case Kind::hwSet:
    case Kind::stuckLow:
    case Kind::ignoreWrites: {
        const auto dot = fault.target.find('.');
        const auto* instance = dot == std::string::npos ? nullptr : design.findInstance(fault.target.substr(0, dot));
        if (!instance)
            return fail(Errc::invalid_argument, fault.spec + ": '" + fault.target +
                                                    "' is not INSTANCE.REGISTER of design " + std::string(design.name));
        if (!instance->ip->findRegister(fault.target.substr(dot + 1)))
            return fail(Errc::invalid_argument, fault.spec + ": " + std::string(instance->ip->name) +
                                                    " has no register " + fault.target.substr(dot + 1));
        if (fault.kind == Kind::hwSet && board::isCosimulated(board, instance->ip->name))
            return fail(Errc::invalid_argument,
                        fault.spec + ": " + std::string(instance->name) + " is co-simulated RTL on board " +
                            board.name + ": hw-set needs a model's register file (stuck-low and "
                                         "ignore-writes work on any window)");
        break;
    }
    case Kind::lutCrc:
    case Kind::designMismatch:
        break;
    }
    return ok();
}

} // namespace camhead::platform
