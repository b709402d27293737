// The head's side of the USB control channel: status, register access with the CLI's refusals, DFU.
#include "camhead/usb/device_service.hpp"

#include <cctype>

namespace camhead::usb {

namespace {

using regs::Access;

std::string accessText(Access access) { return std::string(regs::accessName(access)); }

} // namespace

DeviceService::DeviceService(const regs::Design& design, WindowLookup windows, DeviceIdentity identity,
                             DfuTarget* dfu)
    : design_(design), windows_(std::move(windows)), identity_(std::move(identity)), dfu_(dfu)
{
}

Status DeviceService::controlOut(const Setup& setup, std::span<const std::uint8_t> data)
{
    if (setup.requestType != requestTypeOut || setup.request != static_cast<std::uint8_t>(Request::command))
        return fail(Errc::unsupported, "control OUT request " + hex(setup.request, 2) + " type " +
                                           hex(setup.requestType, 2) + " is not a camhead command");
    auto request = decodeRequest(data);
    if (!request) {
        reply_.reset();
        return fail(request.error());
    }
    reply_ = encodeReply(handle(*request));
    return ok();
}

Result<Bytes> DeviceService::controlIn(const Setup& setup)
{
    if (setup.requestType != requestTypeIn || setup.request != static_cast<std::uint8_t>(Request::reply))
        return fail(Errc::unsupported, "control IN request " + hex(setup.request, 2) + " type " +
                                           hex(setup.requestType, 2) + " is not a camhead reply");
    if (!reply_)
        return fail(Errc::refused, "REPLY without a pending command");
    if (reply_->size() > setup.length)
        return fail(Errc::invalid_argument, "reply of " + std::to_string(reply_->size()) +
                                                " bytes does not fit wLength " + std::to_string(setup.length));
    return *reply_; // kept: a host whose IN stage was lost may ask again
}

void DeviceService::bulkOut(std::span<const std::uint8_t> data)
{
    if (dfu_ && updateMode_)
        dfu_->block(data);
}

void DeviceService::link(bool up)
{
    unlocked_ = false;
    if (!up)
        reply_.reset();
}

ReplyFrame DeviceService::handle(const RequestFrame& request)
{
    Answer answer = dispatch(request);
    return ReplyFrame{request.selector, request.sequence, answer.code, std::move(answer.payload)};
}

namespace {

Answer noUpdateTarget()
{
    return Answer::refuse(Code::notInUpdateMode, "this head has no update target (camheadd runs "
                                                 "without an update root and key)");
}

} // namespace

std::optional<Answer> DeviceService::needUpdateMode() const
{
    if (!dfu_)
        return noUpdateTarget();
    if (!updateMode_)
        return Answer::refuse(Code::notInUpdateMode, "not in update mode: UNLOCK, then ENTER_UPDATE");
    return std::nullopt;
}

Answer DeviceService::dispatch(const RequestFrame& request)
{
    const auto& p = request.payload;
    switch (static_cast<Selector>(request.selector)) {
    case Selector::info: return info();
    case Selector::status: return status();
    case Selector::regRead: return regRead(p);
    case Selector::regWrite: return regWrite(p);
    case Selector::unlock: return unlock(p);
    case Selector::lock:
        unlocked_ = false;
        return Answer::okWith({});
    case Selector::enterUpdate: return enterUpdate();
    default: break;
    }
    const auto selector = static_cast<Selector>(request.selector);
    if (selector >= Selector::dfuBegin && selector <= Selector::dfuClearStatus) {
        if (auto refusal = needUpdateMode())
            return *refusal;
        switch (selector) {
        case Selector::dfuBegin: return dfu_->begin(p);
        case Selector::dfuStatus: return Answer::okWith(encodeDfuStatus(dfu_->status()));
        case Selector::dfuManifest: return dfu_->manifest();
        case Selector::dfuAbort: return dfu_->abort();
        default: return dfu_->clearStatus();
        }
    }
    return Answer::refuse(Code::unknownSelector, "unknown selector " + hex(request.selector, 2));
}

Answer DeviceService::info() const
{
    std::string text = "protocol=" + std::to_string(protocolVersion) + "\n";
    text += "board=" + identity_.board + "\n";
    text += "design=" + std::string(design_.name) + "\n";
    text += "firmware=" + identity_.firmwareVersion + "\n";
    text += "serial=" + identity_.serial + "\n";
    text += std::string("update=") + (dfu_ ? "1" : "0") + "\n";
    return Answer::okWith(toBytes(text));
}

Answer DeviceService::status()
{
    std::string text = std::string("mode=") + (updateMode_ ? "update" : "normal") + "\n";
    text += std::string("unlocked=") + (unlocked_ ? "1" : "0") + "\n";
    // The PL's own identity, read live: a head whose bitstream is not loaded says so here.
    for (const char* name : {"DESIGN_ID", "VERSION"}) {
        std::string key = name;
        for (auto& c : key)
            c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        auto target = resolve(std::string("sysid.") + name);
        if (!target)
            continue;
        auto window = windows_(std::string(target->instance->name));
        auto value = window ? (*window)->read32(target->reg->offset) : Result<std::uint32_t>(fail(window.error()));
        text += "pl_" + key + "=" + (value ? hex(*value, 8) : "error: " + value.error().message()) + "\n";
    }
    if (dfu_) {
        const DfuStatus s = dfu_->status();
        text += "dfu_state=" + std::string(dfuStateName(static_cast<std::uint8_t>(s.state))) + "\n";
        text += "dfu_received=" + std::to_string(s.received) + "\n";
    }
    if (statusLines_)
        for (const auto& [key, value] : statusLines_())
            text += key + "=" + value + "\n";
    if (text.size() > maxPayloadSize)
        text.resize(maxPayloadSize);
    return Answer::okWith(toBytes(text));
}

Result<DeviceService::Target> DeviceService::resolve(std::string_view name) const
{
    const std::string text(name);
    const auto dot = name.find('.');
    if (dot == std::string_view::npos || dot == 0)
        return fail(Errc::not_found, "\"" + text + "\" is not INSTANCE.REGISTER[.FIELD]");
    Target t;
    t.name = text;
    t.instance = design_.findInstance(name.substr(0, dot));
    if (!t.instance)
        return fail(Errc::not_found, "design " + std::string(design_.name) + " has no instance \"" +
                                         std::string(name.substr(0, dot)) + "\"");
    std::string_view rest = name.substr(dot + 1);
    const auto dot2 = rest.find('.');
    t.reg = t.instance->ip->findRegister(rest.substr(0, dot2));
    if (!t.reg)
        return fail(Errc::not_found, std::string(t.instance->name) + " (" + std::string(t.instance->ip->name) +
                                         ") has no register \"" + std::string(rest.substr(0, dot2)) + "\"");
    if (dot2 != std::string_view::npos) {
        t.field = t.reg->findField(rest.substr(dot2 + 1));
        if (!t.field)
            return fail(Errc::not_found, std::string(t.instance->name) + "." + std::string(t.reg->name) +
                                             " has no field \"" + std::string(rest.substr(dot2 + 1)) + "\"");
    }
    return t;
}

RegisterReply DeviceService::describe(const Target& t, std::uint32_t registerValue) const
{
    RegisterReply r;
    r.address = t.instance->base + t.reg->offset;
    r.access = static_cast<std::uint8_t>(t.field ? t.field->access : t.reg->access);
    r.lsb = t.field ? t.field->lsb : 0;
    r.width = t.field ? t.field->width : 32;
    r.value = t.field ? t.field->extract(registerValue) : registerValue;
    return r;
}

Answer DeviceService::regRead(std::span<const std::uint8_t> payload)
{
    auto t = resolve(toText(payload));
    if (!t)
        return Answer::refuse(Code::unknownRegister, t.error().message());
    const Access access = t->field ? t->field->access : t->reg->access;
    if (access == Access::wo)
        return Answer::refuse(Code::writeOnly, t->name + " is write-only (" + accessText(access) +
                                                   "): reading it returns nothing meaningful");
    auto window = windows_(std::string(t->instance->name));
    if (!window)
        return Answer::refuse(Code::deviceError, window.error().message());
    auto value = (*window)->read32(t->reg->offset);
    if (!value)
        return Answer::refuse(Code::deviceError, t->name + ": " + value.error().message());
    return Answer::okWith(encodeRegisterReply(describe(*t, *value)));
}

Answer DeviceService::regWrite(std::span<const std::uint8_t> payload)
{
    if (payload.size() < 5)
        return Answer::refuse(Code::badArgument, "REG_WRITE: payload of " + std::to_string(payload.size()) +
                                                     " bytes, expected value LE32 + register name");
    const std::uint32_t value = getLe32(payload, 0);
    auto t = resolve(toText(payload.subspan(4)));
    if (!t)
        return Answer::refuse(Code::unknownRegister, t.error().message());
    // As camhead-diag: ro and rc registers and fields take no writes.
    const Access regAccess = t->reg->access;
    if (regAccess == Access::ro || regAccess == Access::rc)
        return Answer::refuse(Code::readOnly, t->name + " is read-only (" + accessText(regAccess) +
                                                  "): write refused");
    if (t->field && (t->field->access == Access::ro || t->field->access == Access::rc))
        return Answer::refuse(Code::readOnly, "field " + t->name + " is read-only: write refused");
    if (!unlocked_)
        return Answer::refuse(Code::locked, "write to " + t->name + " refused: the head is locked (UNLOCK first)");
    if (t->field && t->field->width < 32 && value >> t->field->width)
        return Answer::refuse(Code::badArgument, hex(value) + " does not fit " + t->name + " (" +
                                                     std::to_string(t->field->width) + " bits)");
    auto window = windows_(std::string(t->instance->name));
    if (!window)
        return Answer::refuse(Code::deviceError, window.error().message());
    hal::MmioWindow& w = **window;
    const bool readable = regAccess != Access::wo;
    std::uint32_t word = value;
    if (t->field) {
        std::uint32_t base = 0;
        if (readable) {
            auto old = w.read32(t->reg->offset);
            if (!old)
                return Answer::refuse(Code::deviceError, t->name + ": " + old.error().message());
            base = *old;
        }
        // Ones written back into other W1C fields would clear them: mask those out.
        std::uint32_t w1c = regAccess == Access::w1c ? 0xffffffffu : 0u;
        for (const auto& f : t->reg->fields)
            if (f.access == Access::w1c)
                w1c |= f.mask();
        word = t->field->insert(base & ~w1c, value);
    }
    if (auto s = w.write32(t->reg->offset, word); !s)
        return Answer::refuse(Code::deviceError, t->name + ": " + s.error().message());
    std::uint32_t readBack = word;
    if (readable) {
        auto back = w.read32(t->reg->offset);
        if (!back)
            return Answer::refuse(Code::deviceError, t->name + " read-back: " + back.error().message());
        readBack = *back;
    }
    return Answer::okWith(encodeRegisterReply(describe(*t, readBack)));
}

Answer DeviceService::unlock(std::span<const std::uint8_t> payload)
{
    if (payload.size() != 4 || getLe32(payload, 0) != unlockKey)
        return Answer::refuse(Code::badArgument, "UNLOCK: wrong key (expected LE32 " + hex(unlockKey, 8) + ")");
    unlocked_ = true;
    return Answer::okWith({});
}

Answer DeviceService::enterUpdate()
{
    if (!dfu_)
        return noUpdateTarget();
    if (!unlocked_)
        return Answer::refuse(Code::locked, "ENTER_UPDATE refused: the head is locked (UNLOCK first)");
    updateMode_ = true;
    return Answer::okWith({});
}

} // namespace camhead::usb
