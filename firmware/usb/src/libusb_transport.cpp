// The host's real USB backend: libusb-1.0, matching a head by VID:PID or serial number.
#include "camhead/usb/libusb_transport.hpp"

#include <libusb.h>

#include <charconv>

namespace camhead::usb {

namespace {

struct Interface {
    int number = -1;
    std::uint8_t bulkOut = 0;
    std::uint16_t packet = 0;
};

// The camhead interface of the active configuration, if the device has one.
std::optional<Interface> findInterface(libusb_device* device)
{
    libusb_config_descriptor* config = nullptr;
    if (libusb_get_active_config_descriptor(device, &config) != 0)
        return std::nullopt;
    std::optional<Interface> found;
    for (int i = 0; i < config->bNumInterfaces && !found; ++i) {
        const libusb_interface& itf = config->interface[i];
        for (int a = 0; a < itf.num_altsetting && !found; ++a) {
            const libusb_interface_descriptor& d = itf.altsetting[a];
            if (d.bInterfaceClass != interfaceClass || d.bInterfaceSubClass != interfaceSubClass ||
                d.bInterfaceProtocol != interfaceProtocol)
                continue;
            for (int e = 0; e < d.bNumEndpoints; ++e) {
                const libusb_endpoint_descriptor& ep = d.endpoint[e];
                if ((ep.bEndpointAddress & LIBUSB_ENDPOINT_IN) == 0 &&
                    (ep.bmAttributes & 0x03) == LIBUSB_TRANSFER_TYPE_BULK)
                    found = Interface{d.bInterfaceNumber, ep.bEndpointAddress, ep.wMaxPacketSize};
            }
        }
    }
    libusb_free_config_descriptor(config);
    return found;
}

std::string libusbText(int code)
{
    return std::string(libusb_error_name(code)) + " (" + libusb_strerror(code) + ")";
}

std::optional<std::uint16_t> parseHex16(std::string_view text)
{
    if (text.size() != 4)
        return std::nullopt;
    std::uint16_t value = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
    if (ec != std::errc() || end != text.data() + text.size())
        return std::nullopt;
    return value;
}

std::string hex4(std::uint16_t value)
{
    std::string text = hex(value, 4);
    return text.substr(2);
}

struct Context {
    libusb_context* ctx = nullptr;
    ~Context()
    {
        if (ctx)
            libusb_exit(ctx);
    }
};

struct DeviceList {
    libusb_device** devices = nullptr;
    ssize_t count = 0;
    ~DeviceList()
    {
        if (devices)
            libusb_free_device_list(devices, 1);
    }
};

// The serial string, read through a short-lived handle (empty when it cannot be opened).
std::string readSerial(libusb_device* device, const libusb_device_descriptor& desc)
{
    if (desc.iSerialNumber == 0)
        return {};
    libusb_device_handle* handle = nullptr;
    if (libusb_open(device, &handle) != 0)
        return {};
    unsigned char text[256] = {};
    const int n = libusb_get_string_descriptor_ascii(handle, desc.iSerialNumber, text, sizeof text);
    libusb_close(handle);
    return n > 0 ? std::string(reinterpret_cast<char*>(text), static_cast<std::size_t>(n)) : std::string();
}

Result<std::vector<std::pair<libusb_device*, FoundDevice>>> candidates(libusb_context* ctx, DeviceList& list)
{
    list.count = libusb_get_device_list(ctx, &list.devices);
    if (list.count < 0)
        return fail(Errc::io, "libusb_get_device_list: " + libusbText(static_cast<int>(list.count)));
    std::vector<std::pair<libusb_device*, FoundDevice>> out;
    for (ssize_t i = 0; i < list.count; ++i) {
        libusb_device* device = list.devices[i];
        libusb_device_descriptor desc{};
        if (libusb_get_device_descriptor(device, &desc) != 0 || !findInterface(device))
            continue;
        FoundDevice found;
        found.vendor = desc.idVendor;
        found.product = desc.idProduct;
        found.bus = libusb_get_bus_number(device);
        found.address = libusb_get_device_address(device);
        found.serial = readSerial(device, desc);
        out.emplace_back(device, found);
    }
    return out;
}

} // namespace

Result<DeviceMatch> DeviceMatch::parse(const std::string& text)
{
    DeviceMatch match;
    const auto colon = text.find(':');
    if (colon != std::string::npos && colon == 4 && text.size() == 9) {
        match.vendor = parseHex16(std::string_view(text).substr(0, 4));
        match.product = parseHex16(std::string_view(text).substr(5));
        if (!match.vendor || !match.product)
            return fail(Errc::invalid_argument, "--usb " + text + ": VID:PID must be two 4-digit hex numbers");
        return match;
    }
    if (colon != std::string::npos)
        return fail(Errc::invalid_argument, "--usb " + text + ": neither VID:PID (1d6b:0104) nor a serial number");
    match.serial = text;
    return match;
}

std::string DeviceMatch::describe() const
{
    if (vendor)
        return hex4(*vendor) + ":" + hex4(*product);
    return serial.empty() ? std::string("any camhead head") : "serial " + serial;
}

std::string FoundDevice::describe() const
{
    return hex4(vendor) + ":" + hex4(product) + " bus " + std::to_string(bus) + " device " +
           std::to_string(address) + (serial.empty() ? "" : " serial " + serial);
}

Result<std::vector<FoundDevice>> LibusbTransport::list()
{
    Context context;
    if (int rc = libusb_init(&context.ctx); rc != 0)
        return fail(Errc::io, "libusb_init: " + libusbText(rc));
    DeviceList devices;
    auto found = candidates(context.ctx, devices);
    if (!found)
        return fail(found.error());
    std::vector<FoundDevice> out;
    for (auto& [device, info] : *found)
        out.push_back(info);
    return out;
}

Result<std::unique_ptr<LibusbTransport>> LibusbTransport::open(const DeviceMatch& match, unsigned timeoutMs)
{
    std::unique_ptr<LibusbTransport> t(new LibusbTransport());
    t->timeoutMs_ = timeoutMs;
    if (int rc = libusb_init(&t->context_); rc != 0)
        return fail(Errc::io, "libusb_init: " + libusbText(rc));
    DeviceList devices;
    auto found = candidates(t->context_, devices);
    if (!found)
        return fail(found.error());
    std::vector<std::pair<libusb_device*, FoundDevice>> matching;
    for (auto& candidate : *found) {
        const FoundDevice& d = candidate.second;
        if (match.vendor && (d.vendor != *match.vendor || d.product != *match.product))
            continue;
        if (!match.serial.empty() && d.serial != match.serial)
            continue;
        matching.push_back(candidate);
    }
    if (matching.empty())
        return fail(Errc::not_found, "no USB device with the camhead interface matches " + match.describe() +
                                         " (" + std::to_string(found->size()) + " camhead devices attached)");
    if (matching.size() > 1) {
        std::string names;
        for (auto& m : matching)
            names += (names.empty() ? "" : "; ") + m.second.describe();
        return fail(Errc::invalid_argument, std::to_string(matching.size()) + " devices match " +
                                                match.describe() + " (" + names + "): name one by serial");
    }
    libusb_device* device = matching[0].first;
    t->device_ = matching[0].second;
    const auto itf = findInterface(device);
    t->interface_ = itf->number;
    t->bulkOut_ = itf->bulkOut;
    t->bulkPacket_ = itf->packet ? itf->packet : 512;
    if (int rc = libusb_open(device, &t->handle_); rc != 0)
        return fail(t->error(rc, "open"));
    libusb_set_auto_detach_kernel_driver(t->handle_, 1); // LIBUSB_ERROR_NOT_SUPPORTED off Linux: fine
    if (int rc = libusb_claim_interface(t->handle_, t->interface_); rc != 0)
        return fail(t->error(rc, "claim interface " + std::to_string(t->interface_)));
    return t;
}

LibusbTransport::~LibusbTransport()
{
    if (handle_) {
        if (!gone_ && interface_ >= 0)
            libusb_release_interface(handle_, interface_);
        libusb_close(handle_);
    }
    if (context_)
        libusb_exit(context_);
}

Error LibusbTransport::error(int code, const std::string& what)
{
    const std::string prefix = describe() + ": " + what + ": ";
    switch (code) {
    case LIBUSB_ERROR_TIMEOUT:
        return Error(Errc::timeout, prefix + "no answer within " + std::to_string(timeoutMs_) + " ms");
    case LIBUSB_ERROR_PIPE: return Error(Errc::io, prefix + "stalled by the device");
    case LIBUSB_ERROR_NO_DEVICE:
        gone_ = true;
        return Error(Errc::device_gone, prefix + "device unplugged");
    case LIBUSB_ERROR_ACCESS:
        return Error(Errc::io, prefix + libusbText(code) + "; add a udev rule giving you the device");
    case LIBUSB_ERROR_BUSY: return Error(Errc::busy, prefix + "interface claimed by another program");
    default: return Error(Errc::io, prefix + libusbText(code));
    }
}

Status LibusbTransport::controlOut(std::uint8_t request, std::uint16_t value, std::span<const std::uint8_t> data)
{
    if (gone_)
        return fail(Errc::device_gone, describe() + ": device unplugged");
    const int rc = libusb_control_transfer(handle_, requestTypeOut, request, value,
                                           static_cast<std::uint16_t>(interface_),
                                           const_cast<unsigned char*>(data.data()),
                                           static_cast<std::uint16_t>(data.size()), timeoutMs_);
    if (rc < 0)
        return fail(error(rc, "control OUT " + hex(request, 2)));
    if (static_cast<std::size_t>(rc) != data.size())
        return fail(Errc::io, describe() + ": control OUT " + hex(request, 2) + ": sent " + std::to_string(rc) +
                                  " of " + std::to_string(data.size()) + " bytes");
    return ok();
}

Result<Bytes> LibusbTransport::controlIn(std::uint8_t request, std::uint16_t value, std::uint16_t length)
{
    if (gone_)
        return fail(Errc::device_gone, describe() + ": device unplugged");
    Bytes data(length);
    const int rc = libusb_control_transfer(handle_, requestTypeIn, request, value,
                                           static_cast<std::uint16_t>(interface_), data.data(), length,
                                           timeoutMs_);
    if (rc < 0)
        return fail(error(rc, "control IN " + hex(request, 2)));
    data.resize(static_cast<std::size_t>(rc));
    return data;
}

Status LibusbTransport::bulkOut(std::span<const std::uint8_t> data)
{
    if (gone_)
        return fail(Errc::device_gone, describe() + ": device unplugged");
    int sent = 0;
    int rc = libusb_bulk_transfer(handle_, bulkOut_, const_cast<unsigned char*>(data.data()),
                                  static_cast<int>(data.size()), &sent, timeoutMs_);
    if (rc == 0 && static_cast<std::size_t>(sent) != data.size())
        return fail(Errc::io, describe() + ": bulk OUT: sent " + std::to_string(sent) + " of " +
                                  std::to_string(data.size()) + " bytes");
    // The head reads whole block frames: a shorter frame that ends on a packet boundary
    // needs a zero-length packet to end the transfer (PROTOCOL.md).
    if (rc == 0 && data.size() < maxBlockFrameSize && data.size() % bulkPacket_ == 0)
        rc = libusb_bulk_transfer(handle_, bulkOut_, nullptr, 0, &sent, timeoutMs_);
    if (rc != 0)
        return fail(error(rc, "bulk OUT " + hex(bulkOut_, 2)));
    return ok();
}

} // namespace camhead::usb
