// Emulated SPI device with bus time and faults.
#include "camhead/hal/emu/spi_model.hpp"

#include <algorithm>

namespace camhead::hal::emu {

EmuSpiDevice::EmuSpiDevice(std::string name, SpiConfig config,
                           std::shared_ptr<SpiDeviceModel> model, VirtualClock& clock)
    : SpiDevice(std::move(name), config), model_(std::move(model)), clock_(clock)
{
}

Status EmuSpiDevice::doConfigure(const SpiConfig& config)
{
    if (auto status = model_->spiCheckConfig(config); !status)
        return fail(Error(status.error()).context(name() + ": " + model_->modelName()));
    return ok();
}

Status EmuSpiDevice::doTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx)
{
    const std::uint64_t bits = tx.size() * 8ull;
    const Nanos duration =
        csOverhead + Nanos(static_cast<std::int64_t>(bits * 1'000'000'000ull / config().speedHz));
    busyTime_ += duration;
    clock_.advance(duration);

    const SpiFault fault = hook_ ? hook_(tx) : SpiFault::none;
    if (fault == SpiFault::no_response) {
        std::fill(rx.begin(), rx.end(), std::uint8_t{0xff});
        return ok();
    }
    if (auto status = model_->spiTransfer(tx, rx); !status)
        return fail(Error(status.error()).context(name() + ": " + model_->modelName()));
    if (fault == SpiFault::corrupt_read)
        for (auto& byte : rx)
            byte = static_cast<std::uint8_t>(~byte);
    return ok();
}

} // namespace camhead::hal::emu
