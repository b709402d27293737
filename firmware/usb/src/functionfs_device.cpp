// The head's real USB backend: the camhead vendor interface as a FunctionFS gadget function.
#include "camhead/usb/functionfs_device.hpp"

#include <fcntl.h>
#include <linux/usb/ch9.h>
#include <linux/usb/functionfs.h>
#include <endian.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace camhead::usb {

namespace {

void interfaceDescriptor(Bytes& out)
{
    out.insert(out.end(), {USB_DT_INTERFACE_SIZE, USB_DT_INTERFACE, 0, 0, 1, interfaceClass,
                           interfaceSubClass, interfaceProtocol, 1});
}

void bulkOutDescriptor(Bytes& out, std::uint16_t packet)
{
    out.insert(out.end(), {USB_DT_ENDPOINT_SIZE, USB_DT_ENDPOINT, 0x01 | USB_DIR_OUT, USB_ENDPOINT_XFER_BULK});
    putLe16(out, packet);
    out.push_back(0);
}

std::string osError(const std::string& what) { return what + ": " + std::strerror(errno); }

} // namespace

Bytes functionFsDescriptors()
{
    Bytes descs;
    interfaceDescriptor(descs); // full speed
    bulkOutDescriptor(descs, 64);
    interfaceDescriptor(descs); // high speed
    bulkOutDescriptor(descs, 512);
    Bytes out;
    putLe32(out, FUNCTIONFS_DESCRIPTORS_MAGIC_V2);
    putLe32(out, static_cast<std::uint32_t>(20 + descs.size()));
    putLe32(out, FUNCTIONFS_HAS_FS_DESC | FUNCTIONFS_HAS_HS_DESC);
    putLe32(out, 2); // fs_count
    putLe32(out, 2); // hs_count
    out.insert(out.end(), descs.begin(), descs.end());
    return out;
}

Bytes functionFsStrings(const std::string& interfaceName)
{
    Bytes out;
    putLe32(out, FUNCTIONFS_STRINGS_MAGIC);
    putLe32(out, static_cast<std::uint32_t>(16 + 2 + interfaceName.size() + 1));
    putLe32(out, 1); // str_count
    putLe32(out, 1); // lang_count
    putLe16(out, 0x0409);
    out.insert(out.end(), interfaceName.begin(), interfaceName.end());
    out.push_back(0);
    return out;
}

Result<std::unique_ptr<FunctionFsDevice>> FunctionFsDevice::open(const std::filesystem::path& mount,
                                                                 DeviceFunction& function,
                                                                 const std::string& interfaceName)
{
    std::unique_ptr<FunctionFsDevice> d(new FunctionFsDevice(mount, function));
    const std::string ep0 = (mount / "ep0").string();
    d->ep0_ = ::open(ep0.c_str(), O_RDWR | O_CLOEXEC);
    if (d->ep0_ < 0)
        return fail(errno == ENOENT ? Errc::not_found : Errc::io,
                    osError("FunctionFS " + ep0) + " (is functionfs mounted there?)");
    for (const auto& [blob, what] : {std::pair{functionFsDescriptors(), "descriptors"},
                                     std::pair{functionFsStrings(interfaceName), "strings"}}) {
        const ssize_t n = ::write(d->ep0_, blob.data(), blob.size());
        if (n != static_cast<ssize_t>(blob.size()))
            return fail(Errc::io, osError("FunctionFS " + ep0 + ": writing the " + std::string(what)));
    }
    return d;
}

FunctionFsDevice::~FunctionFsDevice()
{
    // Closing ep0 unbinds the function: the endpoints are disabled and a pending bulk read
    // returns ESHUTDOWN, so the bulk thread ends.
    if (ep0_ >= 0)
        ::close(ep0_);
    stopBulk();
}

void FunctionFsDevice::startBulk()
{
    stopBulk();
    const std::string ep1 = (mount_ / "ep1").string();
    ep1_ = ::open(ep1.c_str(), O_RDONLY | O_CLOEXEC);
    if (ep1_ < 0) {
        std::fprintf(stderr, "camhead usb: %s\n", osError("FunctionFS " + ep1).c_str());
        return;
    }
    enabled_ = true;
    bulk_ = std::thread([this] { bulkLoop(); });
}

void FunctionFsDevice::stopBulk()
{
    enabled_ = false;
    if (bulk_.joinable())
        bulk_.join();
    if (ep1_ >= 0)
        ::close(ep1_);
    ep1_ = -1;
}

void FunctionFsDevice::bulkLoop()
{
    Bytes buffer(maxBlockFrameSize);
    while (enabled_) {
        const ssize_t n = ::read(ep1_, buffer.data(), buffer.size());
        if (n < 0) {
            if (errno == EINTR)
                continue;
            if (errno != ESHUTDOWN)
                std::fprintf(stderr, "camhead usb: %s\n", osError("FunctionFS ep1 read").c_str());
            return; // disabled or unbound; ENABLE starts a new reader
        }
        std::lock_guard lock(mutex_);
        function_.bulkOut(std::span(buffer.data(), static_cast<std::size_t>(n)));
    }
}

Status FunctionFsDevice::handleSetup(const Setup& setup)
{
    if (setup.in()) {
        Result<Bytes> reply = fail(Errc::io, "");
        {
            std::lock_guard lock(mutex_);
            reply = function_.controlIn(setup);
        }
        if (!reply) {
            // Reading on an IN request halts ep0: the host sees a STALL.
            [[maybe_unused]] const ssize_t stall = ::read(ep0_, nullptr, 0);
            return ok();
        }
        const std::size_t n = std::min<std::size_t>(reply->size(), setup.length);
        if (::write(ep0_, reply->data(), n) < 0)
            return fail(Errc::io, osError("FunctionFS ep0 reply"));
        return ok();
    }
    if (setup.requestType != requestTypeOut || setup.request != static_cast<std::uint8_t>(Request::command)) {
        // Writing on an OUT request halts ep0 before its data stage: a STALL.
        const std::uint8_t none = 0;
        [[maybe_unused]] const ssize_t stall = ::write(ep0_, &none, 0);
        return ok();
    }
    Bytes data(setup.length);
    const ssize_t n = ::read(ep0_, data.data(), data.size());
    if (n < 0)
        return fail(Errc::io, osError("FunctionFS ep0 data stage"));
    data.resize(static_cast<std::size_t>(n));
    std::lock_guard lock(mutex_);
    if (auto s = function_.controlOut(setup, data); !s)
        std::fprintf(stderr, "camhead usb: control OUT refused: %s\n", s.error().message().c_str());
    return ok();
}

Status FunctionFsDevice::run(const std::atomic<bool>& stop, int pollMs)
{
    usb_functionfs_event events[4];
    while (!stop) {
        pollfd p{ep0_, POLLIN, 0};
        const int ready = ::poll(&p, 1, pollMs);
        if (ready < 0 && errno != EINTR)
            return fail(Errc::io, osError("FunctionFS ep0 poll"));
        if (ready <= 0)
            continue;
        const ssize_t n = ::read(ep0_, events, sizeof events);
        if (n < 0) {
            if (errno == EINTR || errno == EAGAIN)
                continue;
            return fail(Errc::io, osError("FunctionFS ep0 events"));
        }
        for (std::size_t i = 0; i < static_cast<std::size_t>(n) / sizeof events[0]; ++i) {
            const usb_functionfs_event& e = events[i];
            switch (e.type) {
            case FUNCTIONFS_ENABLE:
                startBulk();
                {
                    std::lock_guard lock(mutex_);
                    function_.link(true);
                }
                break;
            case FUNCTIONFS_DISABLE:
            case FUNCTIONFS_UNBIND: {
                {
                    std::lock_guard lock(mutex_);
                    function_.link(false);
                }
                enabled_ = false; // the pending read returns ESHUTDOWN
                stopBulk();
                break;
            }
            case FUNCTIONFS_SETUP: {
                const usb_ctrlrequest& r = e.u.setup;
                const Setup setup{r.bRequestType, r.bRequest, le16toh(r.wValue), le16toh(r.wIndex),
                                  le16toh(r.wLength)};
                if (auto s = handleSetup(setup); !s)
                    return s;
                break;
            }
            default: break; // BIND, SUSPEND, RESUME: nothing to do
            }
        }
    }
    return ok();
}

} // namespace camhead::usb
