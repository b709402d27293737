// Argument checks on top of the SPI hooks.
#include "camhead/hal/spi.hpp"

namespace camhead::hal {

Status SpiDevice::configure(const SpiConfig& config)
{
    if (config.mode > 3)
        return fail(Errc::invalid_argument,
                    name_ + ": SPI mode " + std::to_string(config.mode) + " is not 0..3");
    if (config.speedHz == 0)
        return fail(Errc::invalid_argument, name_ + ": SPI clock must be above 0 Hz");
    if (config.bitsPerWord < 1 || config.bitsPerWord > 32)
        return fail(Errc::invalid_argument, name_ + ": " + std::to_string(config.bitsPerWord) +
                                                " bits per word is not 1..32");
    if (auto status = doConfigure(config); !status)
        return status;
    config_ = config;
    return ok();
}

Status SpiDevice::transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx)
{
    if (tx.size() != rx.size())
        return fail(Errc::invalid_argument,
                    name_ + ": full-duplex transfer needs equal sizes (tx " +
                        std::to_string(tx.size()) + ", rx " + std::to_string(rx.size()) + ")");
    if (tx.empty())
        return fail(Errc::invalid_argument, name_ + ": empty transfer");
    return doTransfer(tx, rx);
}

} // namespace camhead::hal
