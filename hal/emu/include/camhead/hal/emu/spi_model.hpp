// Emulated SPI: a device with a model behind its chip select, with bus time.
#pragma once

#include "camhead/hal/emu/virtual_clock.hpp"
#include "camhead/hal/spi.hpp"

#include <functional>
#include <memory>

namespace camhead::hal::emu {

class SpiDeviceModel {
public:
    virtual ~SpiDeviceModel() = default;
    virtual std::string modelName() const = 0;
    // Refuse (Errc::refused) a mode, word size or clock the part does not support.
    virtual Status spiCheckConfig(const SpiConfig& config) = 0;
    // One chip-select assertion. An unpowered part leaves MISO floating (0xff).
    virtual Status spiTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) = 0;
};

enum class SpiFault : std::uint8_t {
    none,         // the model answers
    no_response,  // MISO floats high: every byte read is 0xff
    corrupt_read, // the model answers, the master reads inverted bits
};
using SpiFaultHook = std::function<SpiFault(std::span<const std::uint8_t> tx)>;

class EmuSpiDevice final : public SpiDevice {
public:
    EmuSpiDevice(std::string name, SpiConfig config, std::shared_ptr<SpiDeviceModel> model,
                 VirtualClock& clock);

    void setFaultHook(SpiFaultHook hook) { hook_ = std::move(hook); }
    SpiDeviceModel& model() { return *model_; }
    Nanos busyTime() const { return busyTime_; }

    // Chip-select setup plus hold around every transfer.
    static constexpr Nanos csOverhead{std::chrono::nanoseconds(200)};

private:
    Status doConfigure(const SpiConfig& config) override;
    Status doTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) override;

    std::shared_ptr<SpiDeviceModel> model_;
    VirtualClock& clock_;
    SpiFaultHook hook_;
    Nanos busyTime_{0};
};

} // namespace camhead::hal::emu
