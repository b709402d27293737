// A long I2C register write sequence that keeps the first error and names its register.
#pragma once

#include "camhead/hal/i2c.hpp"

#include <optional>
#include <string>

namespace camhead::drivers {

// Like the kernel's cci_write(..., &ret): every write after a failure is
// skipped, and status() reports the first failure with its register.
class RegisterSequence {
public:
    RegisterSequence(hal::I2cBus& bus, std::uint8_t address, std::string device)
        : bus_(bus), address_(address), device_(std::move(device))
    {
    }

    void write8(std::uint16_t reg, std::uint8_t value) { write(reg, value, 1); }
    void write16(std::uint16_t reg, std::uint16_t value) { write(reg, value, 2); }

    Status status() const;
    unsigned writes() const { return writes_; }

private:
    void write(std::uint16_t reg, std::uint32_t value, unsigned bytes);

    hal::I2cBus& bus_;
    std::uint8_t address_;
    std::string device_;
    std::optional<Error> error_;
    unsigned writes_ = 0;
};

} // namespace camhead::drivers
