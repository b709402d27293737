// Emulation-only faults: I2C segment hooks, model physics and an MMIO decorator.
#include "emu_faults.hpp"

#include "diag.hpp"

#include "camhead/platform/emu_head.hpp"

#include <algorithm>

namespace camhead::diag {

using hal::emu::I2cFault;

Result<std::uint32_t> FaultyWindow::doRead32(std::uint64_t offset)
{
    auto value = inner_.read32(offset);
    if (!value)
        return value;
    if (auto it = stuckLow_.find(std::uint32_t(offset)); it != stuckLow_.end())
        return *value & ~it->second;
    return value;
}

Status FaultyWindow::doWrite32(std::uint64_t offset, std::uint32_t value)
{
    if (std::find(ignored_.begin(), ignored_.end(), std::uint32_t(offset)) != ignored_.end())
        return ok();
    if (auto it = stuckLow_.find(std::uint32_t(offset)); it != stuckLow_.end())
        value &= ~it->second;
    return inner_.write32(offset, value);
}

namespace {

std::optional<std::uint32_t> number(const std::string& text)
{
    auto value = parseNumber(text, 0xffffffffu);
    return value ? std::optional<std::uint32_t>(std::uint32_t(*value)) : std::nullopt;
}

// "sysid.SCRATCH" -> instance and register, or an error naming the part that is unknown.
Status checkRegister(const regs::Design& design, const std::string& spec, const std::string& text)
{
    const auto dot = text.find('.');
    const auto* instance = design.findInstance(text.substr(0, dot));
    if (dot == std::string::npos || !instance)
        return fail(Errc::invalid_argument,
                    "--emu-fault " + spec + ": '" + text + "' is not INSTANCE.REGISTER of design " +
                        std::string(design.name));
    if (!instance->ip->findRegister(text.substr(dot + 1)))
        return fail(Errc::invalid_argument, "--emu-fault " + spec + ": " +
                                                std::string(instance->ip->name) +
                                                " has no register " + text.substr(dot + 1));
    return ok();
}

// EmuHead does not expose its switch models, so the hook of a device behind a
// switch is reached the way the bus reaches it: switch out of reset, its
// channel on, the responder's hook slot, then everything back as it was.
Status hookBehindSwitch(platform::EmuHead& head, const board::SensorSlot& slot,
                        hal::emu::I2cFaultHook hook)
{
    const auto& board = head.board();
    const auto* mux = board.findMux(slot.mux);
    const auto* resetLine = mux && !mux->resetGpio.empty() ? board.findGpio(mux->resetGpio) : nullptr;
    auto* bus = head.emuI2c(slot.bus);
    if (!mux || !bus)
        return fail(Errc::not_found, "--emu-fault: switch " + slot.mux + " is not emulated");
    if (resetLine)
        if (auto s = head.gpioSim().drive(resetLine->chip, resetLine->line, 1); !s)
            return s;
    const std::uint8_t select = std::uint8_t(1u << unsigned(slot.muxChannel));
    Status status = bus->write(mux->address, std::span(&select, 1));
    if (status) {
        std::vector<hal::emu::I2cSegment::Responder> responders;
        bus->root().collectResponders(slot.address, responders);
        const std::string where = slot.mux + ".ch" + std::to_string(slot.muxChannel);
        auto it = std::find_if(responders.begin(), responders.end(),
                               [&](const auto& r) { return r.where == where; });
        if (it == responders.end())
            status = fail(Errc::not_found, "--emu-fault: no device at " + hex(slot.address, 2) +
                                               " on " + where);
        else
            *it->hook = std::move(hook);
        const std::uint8_t none = 0;
        (void)bus->write(mux->address, std::span(&none, 1));
    }
    if (resetLine)
        (void)head.gpioSim().drive(resetLine->chip, resetLine->line, 0);
    return status;
}

} // namespace

Status EmuFaults::parse(const std::vector<std::string>& specs, const regs::Design& design)
{
    design_ = &design;
    static const std::map<std::string, FaultSpec::Kind> kinds = {
        {"sensor-nack", FaultSpec::Kind::sensorNack},
        {"sensor-corrupt", FaultSpec::Kind::sensorCorrupt},
        {"bus-stuck", FaultSpec::Kind::busStuck},
        {"hw-set", FaultSpec::Kind::hwSet},
        {"stuck-low", FaultSpec::Kind::stuckLow},
        {"ignore-writes", FaultSpec::Kind::ignoreWrites},
        {"lut-corrupt", FaultSpec::Kind::lutCorrupt},
    };
    for (const auto& spec : specs) {
        const auto colon = spec.find(':');
        const std::string kindName = spec.substr(0, colon);
        const std::string arg = colon == std::string::npos ? "" : spec.substr(colon + 1);
        auto it = kinds.find(kindName);
        if (it == kinds.end())
            return fail(Errc::invalid_argument,
                        "--emu-fault " + spec + ": unknown fault '" + kindName +
                            "' (sensor-nack:SLOT, sensor-corrupt:SLOT, bus-stuck:MUX, "
                            "hw-set:IP.REG=V, stuck-low:IP.REG:MASK, ignore-writes:IP.REG, "
                            "lut-corrupt)");
        FaultSpec fault{it->second, arg, 0};
        auto needArg = [&]() -> Status {
            if (arg.empty())
                return fail(Errc::invalid_argument, "--emu-fault " + spec + ": " + kindName +
                                                        " needs an argument");
            return ok();
        };
        switch (fault.kind) {
        case FaultSpec::Kind::sensorNack:
        case FaultSpec::Kind::sensorCorrupt:
            if (auto s = needArg(); !s)
                return s;
            if (!number(arg))
                return fail(Errc::invalid_argument,
                            "--emu-fault " + spec + ": '" + arg + "' is not a camera slot");
            break;
        case FaultSpec::Kind::busStuck:
            if (auto s = needArg(); !s)
                return s;
            break;
        case FaultSpec::Kind::hwSet:
        case FaultSpec::Kind::stuckLow: {
            const char sep = fault.kind == FaultSpec::Kind::hwSet ? '=' : ':';
            const auto at = arg.rfind(sep);
            auto value = at == std::string::npos ? std::nullopt : number(arg.substr(at + 1));
            if (!value)
                return fail(Errc::invalid_argument,
                            "--emu-fault " + spec + ": expected " + kindName + ":IP.REG" +
                                std::string(1, sep) + "VALUE");
            fault.target = arg.substr(0, at);
            fault.value = *value;
            if (auto s = checkRegister(design, spec, fault.target); !s)
                return s;
            break;
        }
        case FaultSpec::Kind::ignoreWrites:
            if (auto s = checkRegister(design, spec, arg); !s)
                return s;
            break;
        case FaultSpec::Kind::lutCorrupt:
            break;
        }
        specs_.push_back(fault);
    }
    return ok();
}

bool EmuFaults::has(FaultSpec::Kind kind) const
{
    return std::any_of(specs_.begin(), specs_.end(), [kind](const auto& f) { return f.kind == kind; });
}

Status EmuFaults::apply(platform::EmuHead& head)
{
    const auto& board = head.board();
    for (const auto& fault : specs_) {
        switch (fault.kind) {
        case FaultSpec::Kind::sensorNack:
        case FaultSpec::Kind::sensorCorrupt: {
            const int slotNumber = int(*number(fault.target));
            auto slot = std::find_if(board.sensors.begin(), board.sensors.end(),
                                     [&](const auto& s) { return s.slot == slotNumber; });
            if (slot == board.sensors.end())
                return fail(Errc::invalid_argument, "--emu-fault: board " + board.name +
                                                        " has no camera slot " + fault.target);
            auto* bus = head.emuI2c(slot->bus);
            if (!bus)
                return fail(Errc::not_found, "--emu-fault: no emulated bus " + slot->bus);
            const I2cFault kind = fault.kind == FaultSpec::Kind::sensorNack ? I2cFault::no_response
                                                                            : I2cFault::corrupt_read;
            // Writes still reach a corrupting sensor; only what the master reads is inverted.
            hal::emu::I2cFaultHook hook = [kind](const hal::I2cMessage& message) {
                return kind == I2cFault::corrupt_read &&
                               message.direction == hal::I2cMessage::Direction::write
                           ? I2cFault::none
                           : kind;
            };
            if (slot->mux.empty()) {
                if (auto s = bus->root().setFaultHook(slot->address, hook); !s)
                    return s;
            } else if (auto s = hookBehindSwitch(head, *slot, std::move(hook)); !s) {
                return s;
            }
            break;
        }
        case FaultSpec::Kind::busStuck: {
            const auto* mux = board.findMux(fault.target);
            if (!mux)
                return fail(Errc::invalid_argument,
                            "--emu-fault bus-stuck: board " + board.name + " has no I2C switch " +
                                fault.target);
            auto* bus = head.emuI2c(mux->bus);
            if (!bus)
                return fail(Errc::not_found, "--emu-fault: no emulated bus " + mux->bus);
            auto s = bus->root().setFaultHook(mux->address,
                                              [](const hal::I2cMessage&) { return I2cFault::stuck_sda; });
            if (!s)
                return s;
            break;
        }
        case FaultSpec::Kind::hwSet: {
            const auto dot = fault.target.find('.');
            auto* model = head.ipModel(fault.target.substr(0, dot));
            if (!model)
                return fail(Errc::not_found, "--emu-fault: no model of " + fault.target);
            if (auto s = model->hwSet(fault.target.substr(dot + 1), fault.value); !s)
                return s;
            break;
        }
        default:
            break;
        }
    }
    return ok();
}

hal::MmioWindow* EmuFaults::wrap(hal::MmioWindow* window)
{
    if (!window || !design_)
        return window;
    if (auto it = wrapped_.find(window->name()); it != wrapped_.end())
        return it->second.get();
    std::map<std::uint32_t, std::uint32_t> stuck;
    std::vector<std::uint32_t> ignored;
    for (const auto& fault : specs_) {
        if (fault.kind != FaultSpec::Kind::stuckLow && fault.kind != FaultSpec::Kind::ignoreWrites)
            continue;
        const auto dot = fault.target.find('.');
        if (fault.target.substr(0, dot) != window->name())
            continue;
        const auto* instance = design_->findInstance(window->name());
        const auto* reg = instance->ip->findRegister(fault.target.substr(dot + 1));
        if (fault.kind == FaultSpec::Kind::stuckLow)
            stuck[reg->offset] |= fault.value;
        else
            ignored.push_back(reg->offset);
    }
    if (stuck.empty() && ignored.empty())
        return window;
    auto faulty = std::make_unique<FaultyWindow>(*window, std::move(stuck), std::move(ignored));
    auto* raw = faulty.get();
    wrapped_[window->name()] = std::move(faulty);
    return raw;
}

} // namespace camhead::diag
