// The head's DFU-style update state machine: blocks with CRC, status, manifest, verify, install.
#pragma once

#include "camhead/usb/protocol.hpp"
#include "camhead/update/slot_store.hpp"
#include "camhead/update/verify_key.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace camhead::usb {

// A selector's answer: a reply code and its payload (on error: the message).
struct Answer {
    Code code = Code::ok;
    Bytes payload;

    static Answer okWith(Bytes payload) { return {Code::ok, std::move(payload)}; }
    static Answer refuse(Code code, const std::string& message) { return {code, toBytes(message)}; }
};

struct DfuConfig {
    std::filesystem::path root; // the SlotStore root ("/" on a head)
    update::VerifyKey key;
    std::string board; // the head's board: bundles for another board are refused
    bool allowDowngrade = false;
    unsigned bootLimit = 3;
    std::optional<std::uint64_t> freeBytes; // SlotStore override (tests)
    std::uint32_t maxImageBytes = 512u << 20;
};

// The download is kept in RAM while the head runs, so an interrupted transfer (unplug,
// timeout) is resumed by a DFU_BEGIN naming the same image (size, block size, crc32):
// the answer tells the block to continue from. Nothing touches the slots until
// DFU_MANIFEST has the whole image, its crc32 matches, the bundle's signature and
// payload hashes verify and the board matches; SlotStore::install then writes the
// inactive slot (power-loss safe). A rejected image is discarded.
class DfuTarget {
public:
    explicit DfuTarget(DfuConfig config);

    // DFU_BEGIN payload: total bytes LE32, block size LE32, image crc32 LE32.
    // Reply payload: first block to send LE32, block count LE32.
    Answer begin(std::span<const std::uint8_t> payload);
    // One bulk OUT block frame; problems show in status().
    void block(std::span<const std::uint8_t> frame);
    DfuStatus status() const;
    Answer manifest();
    Answer abort();
    Answer clearStatus();

    DfuState state() const { return state_; }

private:
    void discard();
    void setError(Code code, std::string message);

    DfuConfig config_;
    DfuState state_ = DfuState::idle;
    Code code_ = Code::ok;
    std::string message_;
    std::string image_;
    std::uint32_t total_ = 0;
    std::uint32_t blockSize_ = 0;
    std::uint32_t imageCrc_ = 0;
    std::uint32_t nextBlock_ = 0;
};

} // namespace camhead::usb
