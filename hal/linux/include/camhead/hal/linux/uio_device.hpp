// A UIO device found by name: its memory map as a window, its interrupt as an event.
#pragma once

#include "camhead/hal/linux/uio_event.hpp"
#include "camhead/hal/linux/uio_window.hpp"
#include "camhead/hal/linux/unique_fd.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace camhead::hal::linux {

// One memory region of a UIO device, as sysfs reports it (maps/mapN/).
struct UioMap {
    std::uint64_t address = 0; // page-aligned physical address
    std::uint64_t size = 0;    // bytes from `address`, including `offset`
    std::uint64_t offset = 0;  // where the registers start within the first page
};

struct UioInfo {
    std::string name;           // the `name` attribute (device-tree node name)
    unsigned index = 0;         // N of uioN
    std::string sysfsPath;      // <sysfsRoot>/uioN
    std::string devicePath;     // <devRoot>/uioN
    std::optional<UioMap> map0; // absent for an interrupt-only device
};

struct UioPaths {
    std::string sysfsRoot = "/sys/class/uio";
    std::string devRoot = "/dev";
};

class UioDevice {
public:
    // Find the uioN whose `name` is `name` and read maps/map0 (sysfs only).
    // Errors: not_found (no such name, or no sysfs root), invalid_argument
    // (two devices share the name), parse (malformed map attribute), io.
    static Result<UioInfo> find(std::string_view name, const UioPaths& paths = {});

    // find() and open the device file read-write.
    static Result<std::unique_ptr<UioDevice>> open(std::string_view name,
                                                   const UioPaths& paths = {});

    const UioInfo& info() const { return info_; }

    // mmap map0 (file offset 0 * page size, per the UIO ABI). The window
    // starts at map0's offset within the page, so offset 0 is the first
    // register. Errors: not_found (no map0), invalid_argument, io.
    Result<std::unique_ptr<UioWindow>> mapWindow() const;

    // The interrupt, on its own duplicate of the device fd.
    Result<std::unique_ptr<UioEvent>> openEvent() const;

private:
    UioDevice(UioInfo info, UniqueFd fd) : info_(std::move(info)), fd_(std::move(fd)) {}

    UioInfo info_;
    UniqueFd fd_;
};

} // namespace camhead::hal::linux
