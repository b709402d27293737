// The head's side of the USB control channel: status, register access with the CLI's refusals, DFU.
#pragma once

#include "camhead/hal/mmio.hpp"
#include "camhead/regs/regmap.hpp"
#include "camhead/usb/dfu_target.hpp"
#include "camhead/usb/transport.hpp"

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace camhead::usb {

struct DeviceIdentity {
    std::string board;
    std::string firmwareVersion;
    std::string serial;
};

// The register window of a design instance ("camrx3"), e.g. Platform::window.
using WindowLookup = std::function<Result<hal::MmioWindow*>(const std::string& instance)>;
// Extra "key=value" lines of STATUS (frame counters, temperatures...), supplied by the daemon.
using StatusLines = std::function<std::vector<std::pair<std::string, std::string>>()>;

// Serves the selectors of PROTOCOL.md. Register names resolve through the design's
// register table and are refused as camhead-diag refuses them: writes to ro and rc
// registers/fields, reads of wo ones; every write needs UNLOCK. W1C registers are
// written as such: a field write sends only that field's bits (no read-modify-write
// that would clear the other pending bits). Unplug (link down) locks again; update mode (entered
// with ENTER_UPDATE while unlocked, and only when a DfuTarget is given) lasts until
// the service ends, so an interrupted download can resume after a replug.
class DeviceService final : public DeviceFunction {
public:
    DeviceService(const regs::Design& design, WindowLookup windows, DeviceIdentity identity,
                  DfuTarget* dfu = nullptr);

    void setStatusLines(StatusLines lines) { statusLines_ = std::move(lines); }

    Status controlOut(const Setup& setup, std::span<const std::uint8_t> data) override;
    Result<Bytes> controlIn(const Setup& setup) override;
    void bulkOut(std::span<const std::uint8_t> data) override;
    void link(bool up) override;

    // One request, as the control path runs it (tests, logs).
    ReplyFrame handle(const RequestFrame& request);

    bool unlocked() const { return unlocked_; }
    bool updateMode() const { return updateMode_; }

private:
    struct Target {
        const regs::Instance* instance = nullptr;
        const regs::Register* reg = nullptr;
        const regs::Field* field = nullptr;
        std::string name;
    };
    Answer dispatch(const RequestFrame& request);
    Answer info() const;
    Answer status();
    Answer regRead(std::span<const std::uint8_t> payload);
    Answer regWrite(std::span<const std::uint8_t> payload);
    Answer unlock(std::span<const std::uint8_t> payload);
    Answer enterUpdate();
    std::optional<Answer> needUpdateMode() const;
    Result<Target> resolve(std::string_view name) const;
    RegisterReply describe(const Target& target, std::uint32_t registerValue) const;

    const regs::Design& design_;
    WindowLookup windows_;
    DeviceIdentity identity_;
    DfuTarget* dfu_;
    StatusLines statusLines_;
    bool unlocked_ = false;
    bool updateMode_ = false;
    std::optional<Bytes> reply_; // of the last command, until the next one
};

} // namespace camhead::usb
