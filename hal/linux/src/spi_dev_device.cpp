// SPI transfers through spidev's SPI_IOC_MESSAGE ioctl.
#include "camhead/hal/linux/spi_dev_device.hpp"

#include "os_error.hpp"

#include <cerrno>
#include <fcntl.h>
#include <limits>
#include <sys/ioctl.h>

namespace camhead::hal::linux {

namespace {

// The spidev request macros expand to _IOC arithmetic with sizeof; keep any
// warnings they raise in one place.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wconversion"
constexpr unsigned long spiMessage1 = SPI_IOC_MESSAGE(1);
constexpr unsigned long spiWriteMode = SPI_IOC_WR_MODE;
constexpr unsigned long spiWriteMaxSpeed = SPI_IOC_WR_MAX_SPEED_HZ;
constexpr unsigned long spiWriteBitsPerWord = SPI_IOC_WR_BITS_PER_WORD;
#pragma GCC diagnostic pop

int ioctlRetry(int fd, unsigned long request, void* argument)
{
    int result = 0;
    do
        result = ::ioctl(fd, request, argument);
    while (result < 0 && errno == EINTR);
    return result;
}

std::uint64_t userPointer(const void* pointer)
{
    return static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(pointer));
}

} // namespace

Result<spi_ioc_transfer> packSpiTransfer(std::span<const std::uint8_t> tx,
                                         std::span<std::uint8_t> rx, const SpiConfig& config)
{
    if (tx.size() != rx.size())
        return fail(Errc::invalid_argument, "tx (" + std::to_string(tx.size()) + ") and rx (" +
                                                std::to_string(rx.size()) + ") sizes differ");
    if (tx.size() > std::numeric_limits<__u32>::max())
        return fail(Errc::invalid_argument,
                    std::to_string(tx.size()) + " bytes do not fit one spidev transfer");
    spi_ioc_transfer transfer{};
    transfer.tx_buf = userPointer(tx.data());
    transfer.rx_buf = userPointer(rx.data());
    transfer.len = static_cast<__u32>(tx.size());
    transfer.speed_hz = config.speedHz;
    transfer.bits_per_word = config.bitsPerWord;
    return transfer;
}

SpiDevDevice::SpiDevDevice(std::string name, UniqueFd fd, const SpiConfig& config)
    : SpiDevice(std::move(name), config), fd_(std::move(fd))
{
}

Result<std::unique_ptr<SpiDevDevice>> SpiDevDevice::open(const std::string& path,
                                                         const SpiConfig& config)
{
    const auto slash = path.find_last_of('/');
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    auto fd = UniqueFd::open(path, O_RDWR | O_CLOEXEC, "spi");
    if (!fd)
        return fail(fd.error());
    std::unique_ptr<SpiDevDevice> device(new SpiDevDevice(std::move(name), std::move(*fd), config));
    if (auto status = device->configure(config); !status)
        return fail(status.error());
    return device;
}

Status SpiDevDevice::doConfigure(const SpiConfig& config)
{
    // SPI_IOC_WR_MODE sets the whole 8-bit mode byte: CPOL/CPHA only, so
    // CS_HIGH, LSB_FIRST, 3WIRE and friends are cleared.
    std::uint8_t mode = config.mode;
    std::uint32_t speed = config.speedHz;
    std::uint8_t bits = config.bitsPerWord;
    if (ioctlRetry(fd_.get(), spiWriteMode, &mode) < 0)
        return fail(osError(name() + ": SPI_IOC_WR_MODE " + std::to_string(mode), errno));
    if (ioctlRetry(fd_.get(), spiWriteMaxSpeed, &speed) < 0)
        return fail(osError(name() + ": SPI_IOC_WR_MAX_SPEED_HZ " + std::to_string(speed), errno));
    if (ioctlRetry(fd_.get(), spiWriteBitsPerWord, &bits) < 0)
        return fail(osError(name() + ": SPI_IOC_WR_BITS_PER_WORD " + std::to_string(bits), errno));
    return ok();
}

Status SpiDevDevice::doTransfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx)
{
    auto transfer = packSpiTransfer(tx, rx, config());
    if (!transfer)
        return fail(transfer.error().context(name()));
    // EMSGSIZE: longer than spidev's bufsiz module parameter (4096 by default).
    if (ioctlRetry(fd_.get(), spiMessage1, &*transfer) < 0)
        return fail(
            osError(name() + ": transfer of " + std::to_string(tx.size()) + " bytes", errno));
    return ok();
}

} // namespace camhead::hal::linux
