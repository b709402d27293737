// The host's real USB backend: libusb-1.0, matching a head by VID:PID or serial number.
#pragma once

#include "camhead/usb/transport.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct libusb_context;
struct libusb_device_handle;

namespace camhead::usb {

// "1d6b:0104" (hex VID:PID), any other text is a serial number; empty: any device that
// has the camhead interface (class ff, subclass 43, protocol 01).
struct DeviceMatch {
    std::optional<std::uint16_t> vendor, product;
    std::string serial;

    static Result<DeviceMatch> parse(const std::string& text);
    std::string describe() const;
};

struct FoundDevice {
    std::uint16_t vendor = 0, product = 0;
    std::uint8_t bus = 0, address = 0;
    std::string serial;
    std::string describe() const; // "1d6b:0104 bus 1 device 7 serial X"
};

// Opens exactly one matching device (several matches are an error listing them), claims
// the camhead interface (detaching a kernel driver if one is bound) and finds its bulk
// OUT endpoint. Errors map libusb's: LIBUSB_ERROR_TIMEOUT -> timeout, LIBUSB_ERROR_PIPE
// -> io "stalled", LIBUSB_ERROR_NO_DEVICE -> device_gone ("unplugged"; every later call
// fails at once), LIBUSB_ERROR_ACCESS -> io with a hint about udev permissions.
class LibusbTransport final : public Transport {
public:
    static Result<std::unique_ptr<LibusbTransport>> open(const DeviceMatch& match, unsigned timeoutMs = 2000);
    // Every attached device with the camhead interface.
    static Result<std::vector<FoundDevice>> list();
    ~LibusbTransport() override;

    std::string describe() const override { return "usb " + device_.describe(); }
    Status controlOut(std::uint8_t request, std::uint16_t value, std::span<const std::uint8_t> data) override;
    Result<Bytes> controlIn(std::uint8_t request, std::uint16_t value, std::uint16_t length) override;
    Status bulkOut(std::span<const std::uint8_t> data) override;

private:
    LibusbTransport() = default;
    Error error(int code, const std::string& what);

    libusb_context* context_ = nullptr;
    libusb_device_handle* handle_ = nullptr;
    FoundDevice device_;
    int interface_ = -1;
    std::uint8_t bulkOut_ = 0;
    std::uint16_t bulkPacket_ = 512;
    unsigned timeoutMs_ = 2000;
    bool gone_ = false;
};

} // namespace camhead::usb
