// I2C transfers through i2c-dev's I2C_RDWR ioctl.
#include "camhead/hal/linux/i2c_dev_bus.hpp"

#include "os_error.hpp"

#include <cerrno>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <sys/ioctl.h>

static_assert(camhead::hal::linux::i2cDevMaxMessages == I2C_RDWR_IOCTL_MAX_MSGS);

namespace camhead::hal::linux {

Status packI2cMessages(std::span<I2cMessage> messages, std::vector<i2c_msg>& out)
{
    out.clear();
    if (messages.size() > i2cDevMaxMessages)
        return fail(Errc::invalid_argument,
                    std::to_string(messages.size()) + " messages exceed the i2c-dev limit of " +
                        std::to_string(i2cDevMaxMessages) + " per transfer");
    out.reserve(messages.size());
    for (std::size_t i = 0; i < messages.size(); ++i) {
        const I2cMessage& message = messages[i];
        if (message.address > 0x7f)
            return fail(Errc::invalid_argument,
                        "address " + hex(message.address, 2) + " is not a 7-bit address");
        if (message.data.size() > i2cDevMaxMessageBytes)
            return fail(Errc::invalid_argument, "message " + std::to_string(i) + " of " +
                                                    std::to_string(message.data.size()) +
                                                    " bytes exceeds the i2c-dev limit of " +
                                                    std::to_string(i2cDevMaxMessageBytes));
        i2c_msg packed{};
        packed.addr = message.address;
        packed.flags = message.direction == I2cMessage::Direction::read ? I2C_M_RD : 0;
        packed.len = static_cast<__u16>(message.data.size());
        packed.buf = message.data.data();
        out.push_back(packed);
    }
    return ok();
}

Errc i2cErrcFromErrno(int err)
{
    switch (err) {
    case ENXIO:
    case EREMOTEIO: return Errc::nack;
    case ETIMEDOUT: return Errc::timeout;
    case EAGAIN: return Errc::arbitration_lost;
    case ENODEV: return Errc::device_gone;
    default: return Errc::io;
    }
}

I2cDevBus::I2cDevBus(std::string name, UniqueFd fd, unsigned long functionality)
    : I2cBus(std::move(name)), fd_(std::move(fd)), functionality_(functionality)
{
}

Result<std::unique_ptr<I2cDevBus>> I2cDevBus::open(const std::string& path)
{
    const auto slash = path.find_last_of('/');
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);

    auto fd = UniqueFd::open(path, O_RDWR | O_CLOEXEC, "i2c");
    if (!fd)
        return fail(fd.error());
    unsigned long funcs = 0;
    if (::ioctl(fd->get(), I2C_FUNCS, &funcs) < 0)
        return fail(osError(Errc::io, name + ": I2C_FUNCS", errno));
    if ((funcs & I2C_FUNC_I2C) == 0)
        return fail(Errc::unsupported,
                    name + ": adapter cannot do plain I2C transfers (no I2C_FUNC_I2C; "
                           "SMBus-only adapters are not supported)");
    return std::unique_ptr<I2cDevBus>(new I2cDevBus(std::move(name), std::move(*fd), funcs));
}

Status I2cDevBus::doTransfer(std::span<I2cMessage> messages)
{
    if (auto status = packI2cMessages(messages, packed_); !status)
        return fail(status.error().context(name()));
    i2c_rdwr_ioctl_data data{};
    data.msgs = packed_.data();
    data.nmsgs = static_cast<__u32>(packed_.size());
    int result = 0;
    do
        result = ::ioctl(fd_.get(), I2C_RDWR, &data);
    while (result < 0 && errno == EINTR);
    if (result < 0) {
        const int err = errno;
        return fail(osError(i2cErrcFromErrno(err),
                            name() + ": transfer of " + std::to_string(messages.size()) +
                                " message" + (messages.size() == 1 ? "" : "s") + " to " +
                                hex(messages.front().address, 2),
                            err));
    }
    return ok();
}

} // namespace camhead::hal::linux
