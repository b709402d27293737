// Emulation-only faults for camhead-diag (--emu-fault KIND[:ARG]), so selftest FAIL paths can be exercised.
#pragma once

#include "camhead/hal/mmio.hpp"
#include "camhead/hal/result.hpp"
#include "camhead/regs/regmap.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace camhead::platform {
class EmuHead;
}

namespace camhead::diag {

// One fault as given on the command line.
struct FaultSpec {
    enum class Kind : std::uint8_t {
        sensorNack,   // sensor-nack:SLOT    the sensor's address is not acknowledged (I2C hook)
        sensorCorrupt,// sensor-corrupt:SLOT reads from the sensor come back inverted (I2C hook)
        busStuck,     // bus-stuck:MUX       SDA held low when the switch is addressed (I2C hook)
        hwSet,        // hw-set:IP.REG=V     the hardware side sets a register to V, whatever its access
        stuckLow,     // stuck-low:IP.REG:MASK  these bits always read 0 (MMIO decorator)
        ignoreWrites, // ignore-writes:IP.REG   writes to the register are lost (MMIO decorator)
        lutCorrupt,   // lut-corrupt         one LUT byte in DDR flips after upload
    };
    Kind kind;
    std::string target;      // slot number, mux name or IP.REG
    std::uint32_t value = 0; // V or MASK
};

// Faults that need no hook in hal/emu: an MMIO window wrapped by camhead-diag.
class FaultyWindow final : public hal::MmioWindow {
public:
    FaultyWindow(hal::MmioWindow& inner, std::map<std::uint32_t, std::uint32_t> stuckLow,
                 std::vector<std::uint32_t> ignoredOffsets)
        : MmioWindow(inner.name(), inner.size(), inner.physBase()), inner_(inner),
          stuckLow_(std::move(stuckLow)), ignored_(std::move(ignoredOffsets))
    {
    }

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override;
    Status doWrite32(std::uint64_t offset, std::uint32_t value) override;

    hal::MmioWindow& inner_;
    std::map<std::uint32_t, std::uint32_t> stuckLow_; // offset -> mask forced to 0
    std::vector<std::uint32_t> ignored_;
};

class EmuFaults {
public:
    // Parses every --emu-fault against the design; errors name the bad spec.
    Status parse(const std::vector<std::string>& specs, const regs::Design& design);
    bool empty() const { return specs_.empty(); }
    bool has(FaultSpec::Kind kind) const;

    // Installs the hook-based faults on the emulated head.
    Status apply(platform::EmuHead& head);
    // The window of `instance`, wrapped when an MMIO fault targets it.
    hal::MmioWindow* wrap(hal::MmioWindow* window);

private:
    std::vector<FaultSpec> specs_;
    const regs::Design* design_ = nullptr;
    std::map<std::string, std::unique_ptr<FaultyWindow>> wrapped_;
};

} // namespace camhead::diag
