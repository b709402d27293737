// An emulated USB link: a host Transport wired straight to a DeviceFunction, with injected faults.
#pragma once

#include "camhead/usb/transport.hpp"

#include <cstdint>
#include <optional>

namespace camhead::usb {

// Every transfer runs the device side synchronously, as the gadget would. Faults are
// armed for the n-th transfer of a kind (counted from 0 since construction), so tests can
// hit exactly one control or bulk transfer:
//   stall      the device stalls it (the function is not called)
//   timeout    the transfer times out; `delivered` says whether the device saw it first
//   unplug     the cable is pulled: this and every later transfer fail with device_gone,
//              the device sees link(false); `delivered` as above
//   corrupt    one data byte of a bulk transfer is flipped in flight
class EmuTransport final : public Transport {
public:
    enum class Kind { control, bulk };
    enum class Fault { stall, timeout, unplug, corrupt };

    explicit EmuTransport(DeviceFunction& device);

    std::string describe() const override { return "emulated usb link"; }
    Status controlOut(std::uint8_t request, std::uint16_t value, std::span<const std::uint8_t> data) override;
    Result<Bytes> controlIn(std::uint8_t request, std::uint16_t value, std::uint16_t length) override;
    Status bulkOut(std::span<const std::uint8_t> data) override;

    // Arms one fault (replacing any armed one) for transfer `index` of `kind`.
    void arm(Kind kind, std::uint64_t index, Fault fault, bool delivered = false);
    void unplug();
    // Plugs the cable back in: the device sees link(true); faults are disarmed.
    void replug();
    bool plugged() const { return plugged_; }

    std::uint64_t controlCount() const { return counts_[0]; }
    std::uint64_t bulkCount() const { return counts_[1]; }

private:
    struct Armed {
        Kind kind;
        std::uint64_t index;
        Fault fault;
        bool delivered;
    };
    // The fault for this transfer, if armed; counts the transfer.
    std::optional<Armed> take(Kind kind);
    Status gone() const;

    DeviceFunction& device_;
    std::optional<Armed> armed_;
    std::uint64_t counts_[2] = {0, 0};
    bool plugged_ = true;
};

} // namespace camhead::usb
