// A SPI device through the kernel's spidev interface (/dev/spidevB.C).
#pragma once

#include "camhead/hal/linux/unique_fd.hpp"
#include "camhead/hal/spi.hpp"

#include <cstdint>
#include <linux/spi/spidev.h>
#include <memory>
#include <span>
#include <string>

namespace camhead::hal::linux {

// One full-duplex spi_ioc_transfer for `tx`/`rx` (equal sizes) with the
// clock and word size of `config`; buffers passed as u64 user pointers as
// the ABI requires on 32- and 64-bit alike. Errors: invalid_argument
// (sizes differ, or too long for the u32 length).
Result<spi_ioc_transfer> packSpiTransfer(std::span<const std::uint8_t> tx,
                                         std::span<std::uint8_t> rx, const SpiConfig& config);

class SpiDevDevice final : public SpiDevice {
public:
    // Open `path` (e.g. "/dev/spidev1.0"; named "spidev1.0") and apply `config`.
    // Errors: not_found, invalid_argument (bad config), io.
    static Result<std::unique_ptr<SpiDevDevice>> open(const std::string& path,
                                                      const SpiConfig& config = {});

private:
    SpiDevDevice(std::string name, UniqueFd fd, const SpiConfig& config);

    Status doConfigure(const SpiConfig& config) override;
    Status doTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) override;

    UniqueFd fd_;
};

} // namespace camhead::hal::linux
