// An emulated USB link: a host Transport wired straight to a DeviceFunction, with injected faults.
#include "camhead/usb/emu_transport.hpp"

namespace camhead::usb {

EmuTransport::EmuTransport(DeviceFunction& device) : device_(device) { device_.link(true); }

void EmuTransport::arm(Kind kind, std::uint64_t index, Fault fault, bool delivered)
{
    armed_ = Armed{kind, index, fault, delivered};
}

void EmuTransport::unplug()
{
    if (!plugged_)
        return;
    plugged_ = false;
    device_.link(false);
}

void EmuTransport::replug()
{
    armed_.reset();
    if (plugged_)
        return;
    plugged_ = true;
    device_.link(true);
}

Status EmuTransport::gone() const { return fail(Errc::device_gone, "emulated usb link: device unplugged"); }

std::optional<EmuTransport::Armed> EmuTransport::take(Kind kind)
{
    const std::uint64_t index = counts_[kind == Kind::control ? 0 : 1]++;
    if (armed_ && armed_->kind == kind && armed_->index == index) {
        auto fault = armed_;
        armed_.reset();
        return fault;
    }
    return std::nullopt;
}

Status EmuTransport::controlOut(std::uint8_t request, std::uint16_t value, std::span<const std::uint8_t> data)
{
    if (!plugged_)
        return gone();
    const auto fault = take(Kind::control);
    const Setup setup{requestTypeOut, request, value, 0, static_cast<std::uint16_t>(data.size())};
    if (fault && fault->fault == Fault::stall)
        return fail(Errc::io, "emulated usb link: control request " + hex(request, 2) + " stalled");
    Bytes copy;
    if (fault && fault->fault == Fault::corrupt && !data.empty()) {
        copy.assign(data.begin(), data.end());
        copy[copy.size() / 2] ^= 0x5a;
        data = copy;
    }
    if (!fault || fault->delivered || fault->fault == Fault::corrupt) {
        if (auto s = device_.controlOut(setup, data); !s)
            return fail(Errc::io, "emulated usb link: control request " + hex(request, 2) +
                                      " stalled (" + s.error().message() + ")");
    }
    if (fault && fault->fault == Fault::timeout)
        return fail(Errc::timeout, "emulated usb link: control request " + hex(request, 2) + " timed out");
    if (fault && fault->fault == Fault::unplug) {
        unplug();
        return gone();
    }
    return ok();
}

Result<Bytes> EmuTransport::controlIn(std::uint8_t request, std::uint16_t value, std::uint16_t length)
{
    if (!plugged_)
        return fail(gone().error());
    const auto fault = take(Kind::control);
    const Setup setup{requestTypeIn, request, value, 0, length};
    if (fault && fault->fault == Fault::stall)
        return fail(Errc::io, "emulated usb link: control request " + hex(request, 2) + " stalled");
    Result<Bytes> reply = Bytes{};
    if (!fault || fault->delivered || fault->fault == Fault::corrupt) {
        reply = device_.controlIn(setup);
        if (!reply)
            return fail(Errc::io, "emulated usb link: control request " + hex(request, 2) +
                                      " stalled (" + reply.error().message() + ")");
        if (reply->size() > length)
            reply->resize(length); // the host asked for less: the data stage ends early
    }
    if (fault && fault->fault == Fault::timeout)
        return fail(Errc::timeout, "emulated usb link: control request " + hex(request, 2) + " timed out");
    if (fault && fault->fault == Fault::unplug) {
        unplug();
        return fail(gone().error());
    }
    if (fault && fault->fault == Fault::corrupt && !reply->empty())
        (*reply)[reply->size() / 2] ^= 0x5a;
    return reply;
}

Status EmuTransport::bulkOut(std::span<const std::uint8_t> data)
{
    if (!plugged_)
        return gone();
    const auto fault = take(Kind::bulk);
    if (fault && fault->fault == Fault::stall)
        return fail(Errc::io, "emulated usb link: bulk OUT stalled");
    if (fault && fault->fault == Fault::corrupt) {
        Bytes copy(data.begin(), data.end());
        if (!copy.empty())
            copy[copy.size() - 1] ^= 0x5a;
        device_.bulkOut(copy);
        return ok();
    }
    if (!fault || fault->delivered)
        device_.bulkOut(data);
    if (fault && fault->fault == Fault::timeout)
        return fail(Errc::timeout, "emulated usb link: bulk OUT timed out");
    if (fault && fault->fault == Fault::unplug) {
        unplug();
        return gone();
    }
    return ok();
}

} // namespace camhead::usb
