// The host's client of the camhead USB control channel: status, registers, unlock, bundle push.
#pragma once

#include "camhead/usb/protocol.hpp"
#include "camhead/usb/transport.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>

namespace camhead::usb {

using KeyValues = std::map<std::string, std::string>;

struct PushOptions {
    std::uint32_t blockSize = maxBlockSize;
    // A block the head rejects (crc, sequence) is resent this many times before giving up.
    unsigned blockRetries = 2;
    // Called after every accepted block: (blocks done, block count).
    std::function<void(std::uint32_t, std::uint32_t)> progress;
};

struct PushReport {
    std::uint32_t blocks = 0;
    std::uint32_t resumedAt = 0; // the first block sent (non-zero: a resumed download)
    std::uint32_t resent = 0;    // blocks sent again after a rejection
    std::string installReport;   // the head's SlotStore report
};

// Every call is one or more command/reply exchanges (PROTOCOL.md). Errors name the
// selector and carry the head's message: a refusal (read-only, locked, bad signature)
// is Errc::refused, a transport failure keeps the transport's code (timeout,
// device_gone for an unplugged head, io for a stall).
class HostClient {
public:
    explicit HostClient(Transport& transport) : transport_(transport) {}

    Result<KeyValues> info();
    Result<KeyValues> status();
    // "camrx0.CTRL" or "camrx0.CTRL.ENABLE"; a field's value is the field, right-aligned.
    Result<RegisterReply> readRegister(std::string_view name);
    // Returns the read-back (the written value for write-only / read-to-clear registers).
    Result<RegisterReply> writeRegister(std::string_view name, std::uint32_t value);
    Status unlock();
    Status lock();
    Status enterUpdate();
    Result<DfuStatus> dfuStatus();
    Status dfuAbort();

    // Unlocks, enters update mode, downloads the bundle (resuming a download of the same
    // bundle the head still holds), polls the status after every block and manifests.
    Result<PushReport> push(std::string_view bundle, const PushOptions& options = {});

    // The raw exchange: one request, its reply payload, or the error as described above.
    Result<Bytes> exchange(Selector selector, const Bytes& payload = {});

private:
    Status clearAfterError(const DfuStatus& status, std::uint32_t& retries, const PushOptions& options);

    Transport& transport_;
    std::uint8_t sequence_ = 0;
};

// "key=value" lines of INFO and STATUS.
KeyValues parseKeyValues(std::string_view text);

} // namespace camhead::usb
