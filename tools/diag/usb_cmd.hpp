// camhead-diag --usb: status, regs read|write and fpga info over the head's USB control channel.
#pragma once

#include "camhead/usb/transport.hpp"

#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace camhead::diag {

// Where a --usb command writes and how it asks: the binary passes stdout, stderr and the
// terminal prompt; tests pass string streams and a scripted answer.
struct UsbIo {
    std::ostream& out;
    std::ostream& err;
    bool json = false;
    // Asked before every write with its description; false: the user declined.
    std::function<bool(const std::string&)> confirm;
    // The first error of a failed command (also on err), for camhead-diag --json's error object.
    std::string error = {};
};

// Runs one command ("status", "regs read X", "regs write X V", "fpga info") over any
// transport (libusb on a host, the emulated link in tests). Exit codes as every command:
// 0 ok; 1 refused by the head, unknown register, unplugged, timed out, stalled or a
// read-back mismatch; 2 usage errors and values the head or the field cannot take.
int runUsb(usb::Transport& link, const std::vector<std::string>& args, UsbIo& io);

} // namespace camhead::diag
