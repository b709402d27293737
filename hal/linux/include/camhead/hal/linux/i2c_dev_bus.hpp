// An I2C bus through the kernel's i2c-dev interface (/dev/i2c-N, I2C_RDWR).
#pragma once

#include "camhead/hal/i2c.hpp"
#include "camhead/hal/linux/unique_fd.hpp"

#include <cstddef>
#include <linux/i2c.h>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace camhead::hal::linux {

// i2c-dev limits: I2C_RDWR_IOCTL_MAX_MSGS messages per ioctl, and 8192 bytes
// per message (i2cdev_ioctl_rdwr refuses longer ones with EINVAL).
inline constexpr std::size_t i2cDevMaxMessages = 42;
inline constexpr std::size_t i2cDevMaxMessageBytes = 8192;

// Fill `out` with one i2c_msg per message (I2C_M_RD for reads), pointing at
// the callers' buffers. Errors: invalid_argument (too many messages, a
// message too long, an address above 0x7f).
Status packI2cMessages(std::span<I2cMessage> messages, std::vector<i2c_msg>& out);

// errno of a failed I2C_RDWR: ENXIO/EREMOTEIO -> nack, ETIMEDOUT -> timeout,
// EAGAIN -> arbitration_lost, ENODEV -> device_gone, anything else -> io.
Errc i2cErrcFromErrno(int err);

class I2cDevBus final : public I2cBus {
public:
    // Open `path` (e.g. "/dev/i2c-0"; the bus is named after the file, "i2c-0")
    // and require plain I2C transfers (I2C_FUNC_I2C).
    // Errors: not_found, unsupported (an SMBus-only adapter), io.
    static Result<std::unique_ptr<I2cDevBus>> open(const std::string& path);

    unsigned long functionality() const { return functionality_; }

private:
    I2cDevBus(std::string name, UniqueFd fd, unsigned long functionality);

    Status doTransfer(std::span<I2cMessage> messages) override;

    UniqueFd fd_;
    unsigned long functionality_;
    std::vector<i2c_msg> packed_;
};

} // namespace camhead::hal::linux
