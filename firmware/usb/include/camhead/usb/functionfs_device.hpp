// The head's real USB backend: the camhead vendor interface as a FunctionFS gadget function.
#pragma once

#include "camhead/usb/transport.hpp"

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace camhead::usb {

// ep0 blobs written at start (linux/usb/functionfs.h): descriptors in the v2 format
// (FUNCTIONFS_DESCRIPTORS_MAGIC_V2, full and high speed: one vendor interface ff/43/01
// with bulk OUT ep1, 64 / 512-byte packets) and one en-US string, the interface name.
Bytes functionFsDescriptors();
Bytes functionFsStrings(const std::string& interfaceName);

// The gadget is set up outside (configfs: functions/ffs.camhead, mounted at `mount`, the
// UDC bound after this wrote its descriptors). ep0 events drive the DeviceFunction:
// ENABLE / DISABLE / UNBIND -> link(); SETUP -> controlIn (reply written, or a stall on
// error) or controlOut (a request other than COMMAND is stalled at once; a COMMAND's data
// stage is read, then handled, so a frame the head refuses shows as a stalled REPLY). Bulk OUT ep1 is read by a thread while the function is enabled; one
// read is one block frame (the host ends short frames with a zero-length packet).
class FunctionFsDevice {
public:
    static Result<std::unique_ptr<FunctionFsDevice>> open(const std::filesystem::path& mount,
                                                          DeviceFunction& function,
                                                          const std::string& interfaceName = "camhead control");
    ~FunctionFsDevice();

    // Handles ep0 events until stop is set (checked every pollMs) or ep0 fails.
    Status run(const std::atomic<bool>& stop, int pollMs = 200);

private:
    FunctionFsDevice(std::filesystem::path mount, DeviceFunction& function)
        : mount_(std::move(mount)), function_(function)
    {
    }
    Status handleSetup(const Setup& setup);
    void startBulk();
    void stopBulk();
    void bulkLoop();

    std::filesystem::path mount_;
    DeviceFunction& function_;
    std::mutex mutex_; // one DeviceFunction call at a time (ep0 loop and bulk thread)
    int ep0_ = -1;
    int ep1_ = -1;
    std::thread bulk_;
    std::atomic<bool> enabled_{false};
};

} // namespace camhead::usb
