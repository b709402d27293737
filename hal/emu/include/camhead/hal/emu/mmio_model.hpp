// Emulated MMIO: a window that dispatches to a device model and logs accesses.
#pragma once

#include "camhead/hal/mmio.hpp"

#include <cstdint>
#include <vector>

namespace camhead::hal::emu {

// The bus side of an emulated IP core. Offsets are already checked by the
// window (aligned, inside the window).
class MmioDeviceModel {
public:
    virtual ~MmioDeviceModel() = default;
    virtual Result<std::uint32_t> mmioRead(std::uint64_t offset) = 0;
    virtual Status mmioWrite(std::uint64_t offset, std::uint32_t value) = 0;
};

struct MmioAccess {
    enum class Kind : std::uint8_t { read, write };
    Kind kind;
    std::uint64_t offset;
    std::uint32_t value; // value read or written (0 for a failed read)
    bool ok;
};

class EmuMmioWindow final : public MmioWindow {
public:
    EmuMmioWindow(std::string name, std::uint64_t size, std::uint64_t physBase,
                  MmioDeviceModel& model)
        : MmioWindow(std::move(name), size, physBase), model_(model)
    {
    }

    const std::vector<MmioAccess>& log() const { return log_; }
    void clearLog() { log_.clear(); }
    void setLogging(bool enabled) { logging_ = enabled; }

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override;
    Status doWrite32(std::uint64_t offset, std::uint32_t value) override;

    MmioDeviceModel& model_;
    std::vector<MmioAccess> log_;
    bool logging_ = true;
};

} // namespace camhead::hal::emu
