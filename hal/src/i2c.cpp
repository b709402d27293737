// Argument checks and register helpers on top of the I2C transfer hook.
#include "camhead/hal/i2c.hpp"

#include <array>

namespace camhead::hal {

Status I2cBus::transfer(std::span<I2cMessage> messages)
{
    if (messages.empty())
        return fail(Errc::invalid_argument, name_ + ": empty transfer");
    for (const auto& message : messages) {
        if (message.address > 0x7f)
            return fail(Errc::invalid_argument,
                        name_ + ": address " + hex(message.address, 2) + " is not a 7-bit address");
    }
    return doTransfer(messages);
}

Status I2cBus::write(std::uint8_t address, std::span<const std::uint8_t> bytes)
{
    // The HAL message type is mutable for reads; a write never modifies it.
    std::span<std::uint8_t> data(const_cast<std::uint8_t*>(bytes.data()), bytes.size());
    std::array messages{I2cMessage::write(address, data)};
    return transfer(messages);
}

Status I2cBus::read(std::uint8_t address, std::span<std::uint8_t> buffer)
{
    std::array messages{I2cMessage::read(address, buffer)};
    return transfer(messages);
}

Status I2cBus::writeRead(std::uint8_t address, std::span<const std::uint8_t> out,
                         std::span<std::uint8_t> in)
{
    std::span<std::uint8_t> data(const_cast<std::uint8_t*>(out.data()), out.size());
    std::array messages{I2cMessage::write(address, data), I2cMessage::read(address, in)};
    return transfer(messages);
}

Result<std::uint8_t> I2cBus::readReg8(std::uint8_t address, std::uint8_t reg)
{
    std::array<std::uint8_t, 1> out{reg};
    std::array<std::uint8_t, 1> in{};
    if (auto status = writeRead(address, out, in); !status)
        return fail(status.error());
    return in[0];
}

Status I2cBus::writeReg8(std::uint8_t address, std::uint8_t reg, std::uint8_t value)
{
    std::array<std::uint8_t, 2> out{reg, value};
    return write(address, out);
}

Result<std::uint32_t> I2cBus::readReg16(std::uint8_t address, std::uint16_t reg,
                                        unsigned valueBytes)
{
    if (valueBytes < 1 || valueBytes > 4)
        return fail(Errc::invalid_argument, name_ + ": register value width must be 1..4 bytes");
    std::array<std::uint8_t, 2> out{static_cast<std::uint8_t>(reg >> 8),
                                    static_cast<std::uint8_t>(reg)};
    std::array<std::uint8_t, 4> in{};
    if (auto status = writeRead(address, out, std::span(in).first(valueBytes)); !status)
        return fail(status.error());
    std::uint32_t value = 0;
    for (unsigned i = 0; i < valueBytes; ++i)
        value = (value << 8) | in[i];
    return value;
}

Status I2cBus::writeReg16(std::uint8_t address, std::uint16_t reg, std::uint32_t value,
                          unsigned valueBytes)
{
    if (valueBytes < 1 || valueBytes > 4)
        return fail(Errc::invalid_argument, name_ + ": register value width must be 1..4 bytes");
    if (valueBytes < 4 && value >> (8 * valueBytes) != 0)
        return fail(Errc::invalid_argument, name_ + ": value " + hex(value) + " does not fit in " +
                                                std::to_string(valueBytes) + " bytes");
    std::array<std::uint8_t, 6> out{static_cast<std::uint8_t>(reg >> 8),
                                    static_cast<std::uint8_t>(reg)};
    for (unsigned i = 0; i < valueBytes; ++i)
        out[2 + i] = static_cast<std::uint8_t>(value >> (8 * (valueBytes - 1 - i)));
    return write(address, std::span(out).first(2 + valueBytes));
}

Result<bool> I2cBus::probe(std::uint8_t address)
{
    auto status = write(address, {});
    if (status)
        return true;
    if (status.error().code() == Errc::nack)
        return false;
    return fail(status.error());
}

} // namespace camhead::hal
