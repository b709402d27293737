// camhead-diag --usb: the head's USB control channel (firmware/usb/PROTOCOL.md) through usb::HostClient.
#include "usb_cmd.hpp"

#include "regref.hpp"

#include "camhead/drivers/sysid.hpp"
#include "camhead/usb/host_client.hpp"

#include <nlohmann/json.hpp>

#include <optional>

namespace camhead::diag {

using nlohmann::json;

namespace {

// A document as printed: what the head reports may be any bytes, so dump() must not throw on them.
std::string text(const json& document) { return document.dump(2, ' ', false, json::error_handler_t::replace); }

class UsbCommand {
public:
    UsbCommand(usb::Transport& link, UsbIo& io) : link_(link), head_(link), io_(io) {}

    int run(const std::vector<std::string>& args);

private:
    int status();
    int regsRead(const std::string& name);
    int regsWrite(const std::string& name, const std::string& valueText);
    int fpgaInfo();

    // The head's error: exit 2 for a value the head cannot take, 1 for everything else.
    int failed(const Error& error)
    {
        io_.err << "camhead-diag: " << error.message() << "\n";
        note(error.message());
        return error.code() == Errc::invalid_argument ? 2 : 1;
    }
    int usage(const std::string& message)
    {
        io_.err << "camhead-diag --usb: " << message << " (camhead-diag --usb --help)\n";
        note(message);
        return 2;
    }
    // A failure not reported through failed(): a plain line on err, kept for --json.
    int refused(const std::string& message)
    {
        io_.err << "camhead-diag: " << message << "\n";
        note(message);
        return 1;
    }
    void note(const std::string& message)
    {
        if (io_.error.empty())
            io_.error = message;
    }
    // The design the head's INFO names; null (with a note) when this tool does not know it.
    Result<const regs::Design*> design();
    // The register as the host's copy of the design knows it (for enums, address, masks).
    std::optional<RegisterRef> localRef(const std::string& name);

    usb::Transport& link_;
    usb::HostClient head_;
    UsbIo& io_;
    std::optional<usb::KeyValues> info_;
    const regs::Design* design_ = nullptr;
};

Result<const regs::Design*> UsbCommand::design()
{
    if (info_)
        return design_;
    auto info = head_.info();
    if (!info)
        return fail(info.error());
    info_ = *info;
    const std::string name = info_->count("design") ? info_->at("design") : "";
    design_ = regs::findDesign(name);
    if (!design_)
        io_.err << "camhead-diag: note: " << link_.describe() << " runs design '" << name
                << "', unknown to this camhead-diag: enum names and field masks are not available\n";
    return design_;
}

std::optional<RegisterRef> UsbCommand::localRef(const std::string& name)
{
    if (!design_)
        return std::nullopt;
    auto ref = resolveRegister(*design_, name);
    return ref ? std::optional<RegisterRef>(*ref) : std::nullopt; // the head names the problem
}

int UsbCommand::run(const std::vector<std::string>& args)
{
    const std::string command = args.empty() ? "" : args[0];
    if (command == "status") {
        if (args.size() != 1)
            return usage("status takes no arguments");
        return status();
    }
    if (command == "regs") {
        const std::string sub = args.size() > 1 ? args[1] : "";
        if (sub == "read" && args.size() == 3)
            return regsRead(args[2]);
        if (sub == "write" && args.size() == 4)
            return regsWrite(args[2], args[3]);
        return usage("regs takes read IP.REG[.FIELD] or write IP.REG[.FIELD] VALUE over USB");
    }
    if (command == "fpga") {
        if (args.size() != 2 || args[1] != "info")
            return usage("fpga takes info");
        return fpgaInfo();
    }
    if (command.empty())
        return usage("missing command");
    return usage("'" + command + "' is not available over USB (status, regs read|write, fpga info)");
}

int UsbCommand::status()
{
    auto d = design();
    if (!d)
        return failed(d.error());
    auto status = head_.status();
    if (!status)
        return failed(status.error());
    if (io_.json) {
        io_.out << text(json{{"device", link_.describe()}, {"info", *info_}, {"status", *status}}) << "\n";
        return 0;
    }
    for (const auto* section : {&*info_, &*status})
        for (const auto& [key, value] : *section)
            io_.out << key << "=" << value << "\n";
    return 0;
}

int UsbCommand::regsRead(const std::string& name)
{
    if (auto d = design(); !d)
        return failed(d.error());
    auto reply = head_.readRegister(name);
    if (!reply)
        return failed(reply.error());
    const auto ref = localRef(name);
    const auto access = static_cast<regs::Access>(reply->access);
    if (access == regs::Access::rc)
        io_.err << "camhead-diag: note: reading " << name << " cleared it\n";
    const regs::Field* field = ref ? ref->field : nullptr;
    const bool isField = reply->width < 32;
    if (io_.json) {
        json out = {{"register", name}, {"address", reply->address}, {"value", reply->value},
                    {"access", std::string(regs::accessName(access))}, {"lsb", reply->lsb},
                    {"width", reply->width}};
        if (field)
            if (const auto* e = field->findEnum(reply->value))
                out["enum"] = std::string(e->name);
        io_.out << text(out) << "\n";
    } else if (field) {
        io_.out << fieldText(*field, reply->value) << "\n";
    } else if (isField) {
        io_.out << reply->value << "\n";
    } else {
        io_.out << hex(reply->value, 8) << "\n";
    }
    return 0;
}

int UsbCommand::regsWrite(const std::string& name, const std::string& valueText)
{
    if (auto d = design(); !d)
        return failed(d.error());
    const auto ref = localRef(name);
    std::optional<std::uint32_t> value;
    if (ref && ref->field) {
        value = fieldValue(*ref->field, valueText);
        if (!value) {
            std::string names;
            for (const auto& e : ref->field->enums)
                names += " " + std::string(e.name);
            return usage("'" + valueText + "' is not a value of " + name + " (" +
                         std::to_string(ref->field->width) + " bits" +
                         (names.empty() ? "" : ", or one of:" + names) + ")");
        }
    } else {
        auto number = parseNumber(valueText, 0xffffffffu);
        if (!number)
            return usage("'" + valueText + "' is not a 32-bit value" +
                         (ref ? "" : " (enum names need a register this camhead-diag knows)"));
        value = static_cast<std::uint32_t>(*number);
    }
    const bool w1c = ref && ref->reg->access == regs::Access::w1c;
    const std::string target = ref ? name + " (" + hex(ref->address(), 8) + ")" : name;
    const std::string what = target + " = " + hex(*value) + (w1c ? " (write 1 to clear)" : "");
    if (io_.confirm && !io_.confirm("write " + what + " via " + link_.describe())) {
        return refused("write to " + target + " not confirmed");
    }
    if (auto s = head_.unlock(); !s)
        return failed(s.error());
    auto reply = head_.writeRegister(name, *value);
    const std::string via = " via " + link_.describe();
    if (!reply) {
        io_.err << "camhead-diag: write " << what << via << ": not written: " << reply.error().message() << "\n";
        note("write " + what + via + ": not written: " + reply.error().message());
        if (reply.error().code() != Errc::device_gone)
            if (auto s = head_.lock(); !s)
                io_.err << "camhead-diag: warning: the head stays unlocked: " << s.error().message() << "\n";
        return failed(reply.error());
    }
    const auto access = static_cast<regs::Access>(reply->access);
    const bool readBack = access != regs::Access::wo && !(ref && ref->reg->access == regs::Access::wo);
    io_.err << "camhead-diag: write " << what << via << ": "
            << (readBack ? "read back " + hex(reply->value, 8) : std::string("write-only: no read-back")) << "\n";
    if (auto s = head_.lock(); !s)
        io_.err << "camhead-diag: warning: the head stays unlocked: " << s.error().message() << "\n";
    if (io_.json) {
        json out = {{"register", name}, {"address", reply->address}, {"written", *value}};
        if (readBack)
            out["read_back"] = reply->value;
        io_.out << text(out) << "\n";
    } else if (!readBack) {
        io_.out << "written (write-only, no read-back)\n";
    } else if (ref && ref->field) {
        io_.out << fieldText(*ref->field, reply->value) << "\n";
    } else {
        io_.out << (reply->width < 32 ? std::to_string(reply->value) : hex(reply->value, 8)) << "\n";
    }
    // As the other paths: rw bits that did not take fail the write. The reply carries the
    // field right-aligned, or the whole register.
    if (readBack && access == regs::Access::rw) {
        std::uint32_t mask = reply->width < 32 ? (1u << reply->width) - 1 : 0xffffffffu;
        if (ref && !ref->field)
            mask = readBackMask(*ref->reg);
        if ((reply->value ^ *value) & mask) {
            return refused(name + ": read back " + hex(reply->value, 8) + " differs from " + hex(*value, 8) +
                           " in bits " + hex((reply->value ^ *value) & mask, 8));
        }
    }
    return 0;
}

int UsbCommand::fpgaInfo()
{
    auto d = design();
    if (!d)
        return failed(d.error());
    drivers::DesignIdentity id;
    for (auto [name, target] : {std::pair{"MAGIC", &id.magic}, std::pair{"DESIGN_ID", &id.designId},
                                std::pair{"VERSION", &id.version}, std::pair{"BUILD_TIMESTAMP", &id.buildTimestamp},
                                std::pair{"CAPS", &id.caps}}) {
        auto reply = head_.readRegister(std::string("sysid.") + name);
        if (!reply)
            return failed(reply.error());
        *target = reply->value;
    }
    const bool magicOk = id.magic == 0x43414d48u;
    const auto* loaded = regs::findDesignById(id.designId);
    const auto* expected = *d;
    const bool matches = magicOk && expected && loaded == expected && (id.version >> 16) == (expected->version >> 16);
    json caps = json::object();
    if (loaded)
        if (const auto* sysid = loaded->findInstance("sysid"))
            if (const auto* reg = sysid->ip->findRegister("CAPS"))
                for (const auto& field : reg->fields)
                    caps[std::string(field.name)] = field.extract(id.caps);
    const std::string build = buildTimeText(id.buildTimestamp);
    const std::string reported = info_->count("design") ? info_->at("design") : "";
    if (io_.json) {
        io_.out << text(json{{"device", link_.describe()}, {"magic", id.magic}, {"magic_ok", magicOk},
                        {"design_id", id.designId},
                        {"design", loaded ? json(std::string(loaded->name)) : json()},
                        {"version", id.versionString()}, {"build_timestamp", id.buildTimestamp},
                        {"caps", caps}, {"expected_design", reported}, {"matches", matches}})
                << "\n";
    } else {
        io_.out << "magic       " << hex(id.magic, 8) << (magicOk ? " (CAMH)" : " (not a camhead bitstream)") << "\n";
        io_.out << "design id   " << hex(id.designId, 8) << " ("
                << (loaded ? std::string(loaded->name) : std::string("unknown design")) << ")\n";
        io_.out << "version     " << id.versionString() << "\n";
        io_.out << "build       " << build << "\n";
        io_.out << "caps        " << hex(id.caps, 8) << ":";
        for (const auto& [name, value] : caps.items())
            io_.out << " " << name << "=" << value.get<unsigned>();
        io_.out << "\n";
        io_.out << "expected    " << reported
                << (expected ? " " + drivers::versionString(expected->version) : std::string(" (unknown here)"))
                << " (the head's INFO): " << (matches ? "matches" : "MISMATCH") << "\n";
    }
    return matches ? 0 : 1;
}

} // namespace

int runUsb(usb::Transport& link, const std::vector<std::string>& args, UsbIo& io)
{
    UsbCommand command(link, io);
    return command.run(args);
}

} // namespace camhead::diag
