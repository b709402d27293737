// Emulated I2C bus: address resolution through mux channels, faults, bus time.
#include "camhead/hal/emu/i2c_model.hpp"

#include <algorithm>

namespace camhead::hal::emu {

bool I2cSegment::addressUsedHereOrAbove(std::uint8_t address) const
{
    for (const auto* segment = this; segment; segment = segment->parent_)
        if (segment->slots_.count(address))
            return true;
    return false;
}

Status I2cSegment::attach(std::uint8_t address, std::shared_ptr<I2cDeviceModel> model)
{
    if (address > 0x7f)
        return fail(Errc::invalid_argument,
                    name_ + ": " + hex(address, 2) + " is not a 7-bit I2C address");
    if (addressUsedHereOrAbove(address))
        return fail(Errc::busy, name_ + ": address " + hex(address, 2) + " is already taken (" +
                                    model->modelName() + " cannot share it)");
    slots_[address] = Slot{std::move(model), nullptr, {}};
    return ok();
}

Status I2cSegment::attachMux(std::uint8_t address, std::shared_ptr<I2cMuxModel> mux)
{
    if (auto status = attach(address, mux); !status)
        return status;
    for (std::size_t ch = 0; ch < mux->channelCount(); ++ch)
        mux->channel(ch).setParent(this);
    slots_[address].mux = std::move(mux);
    return ok();
}

Status I2cSegment::setFaultHook(std::uint8_t address, I2cFaultHook hook)
{
    auto it = slots_.find(address);
    if (it == slots_.end())
        return fail(Errc::not_found, name_ + ": no device at " + hex(address, 2));
    it->second.hook = std::move(hook);
    return ok();
}

void I2cSegment::collectResponders(std::uint8_t address, std::vector<Responder>& out) const
{
    if (auto it = slots_.find(address); it != slots_.end())
        out.push_back({it->second.model.get(), const_cast<I2cFaultHook*>(&it->second.hook), name_});
    for (const auto& [muxAddress, slot] : slots_) {
        if (!slot.mux)
            continue;
        for (std::size_t ch = 0; ch < slot.mux->channelCount(); ++ch)
            if (slot.mux->channelEnabled(ch))
                slot.mux->channel(ch).collectResponders(address, out);
    }
}

void I2cSegment::listDevices(std::vector<Entry>& out) const
{
    for (const auto& [address, slot] : slots_) {
        out.push_back({name_, address, slot.model->modelName()});
        if (slot.mux)
            for (std::size_t ch = 0; ch < slot.mux->channelCount(); ++ch)
                slot.mux->channel(ch).listDevices(out);
    }
}

std::uint64_t i2cTransferBits(std::span<const I2cMessage> messages)
{
    std::uint64_t bits = 1; // STOP
    for (const auto& message : messages)
        bits += 1 + 9 + 9 * message.data.size(); // (repeated) START, address, data
    return bits;
}

EmuI2cBus::EmuI2cBus(std::string name, std::uint32_t clockHz, VirtualClock& clock)
    : I2cBus(name), clockHz_(clockHz), clock_(clock), root_(std::move(name))
{
}

void EmuI2cBus::spend(std::uint64_t bits)
{
    const Nanos duration(static_cast<std::int64_t>(bits * 1'000'000'000ull / clockHz_));
    bits_ += bits;
    busyTime_ += duration;
    clock_.advance(duration);
}

void EmuI2cBus::recoverBus()
{
    stuck_ = false;
    spend(10);
}

Status EmuI2cBus::runMessage(I2cMessage& message, std::uint64_t& bits)
{
    bits += 1 + 9; // START and address byte
    std::vector<I2cSegment::Responder> responders;
    root_.collectResponders(message.address, responders);
    if (responders.size() > 1)
        return fail(Errc::arbitration_lost,
                    name() + ": address " + hex(message.address, 2) + " answered on both " +
                        responders[0].where + " and " + responders[1].where +
                        " (two mux channels enabled?)");

    I2cFault fault = I2cFault::none;
    if (!responders.empty() && *responders[0].hook)
        fault = (*responders[0].hook)(message);
    if (fault == I2cFault::stuck_sda)
        stuck_ = true;
    if (stuck_)
        return fail(Errc::timeout, name() + ": SDA held low, bus stuck");

    const bool isRead = message.direction == I2cMessage::Direction::read;
    auto* model = responders.empty() ? nullptr : responders[0].model;
    if (!model || fault == I2cFault::no_response || !model->i2cAddressAck(message.direction))
        return fail(Errc::nack, name() + ": address " + hex(message.address, 2) + " (" +
                                    (isRead ? "read" : "write") + ") not acknowledged");
    if (fault == I2cFault::nack && !message.data.empty()) {
        bits += 9;
        return fail(Errc::nack, name() + ": " + model->modelName() + " at " +
                                    hex(message.address, 2) + " did not acknowledge data byte 0");
    }
    bits += 9 * message.data.size();
    Status status = isRead ? model->i2cRead(message.data) : model->i2cWrite(message.data);
    if (!status)
        return fail(Error(status.error())
                        .context(name() + ": " + model->modelName() + " at " +
                                 hex(message.address, 2)));
    if (isRead && fault == I2cFault::corrupt_read)
        for (auto& byte : message.data)
            byte = static_cast<std::uint8_t>(~byte);
    return ok();
}

Status EmuI2cBus::doTransfer(std::span<I2cMessage> messages)
{
    ++transfers_;
    if (stuck_) {
        // A master waits for the bus to go idle, then gives up.
        busyTime_ += stuckTimeout;
        clock_.advance(stuckTimeout);
        return fail(Errc::timeout, name() + ": SDA held low, bus stuck (recover the bus first)");
    }
    std::uint64_t bits = 1; // final STOP
    Status status = ok();
    std::vector<I2cDeviceModel*> touched;
    for (auto& message : messages) {
        status = runMessage(message, bits);
        if (!status)
            break; // the master sends STOP after a NACK
    }
    // Every device that saw this transfer sees the STOP.
    for (auto& message : messages) {
        std::vector<I2cSegment::Responder> responders;
        root_.collectResponders(message.address, responders);
        for (auto& r : responders)
            if (std::find(touched.begin(), touched.end(), r.model) == touched.end())
                touched.push_back(r.model);
    }
    for (auto* model : touched)
        model->i2cStop();
    spend(bits);
    return status;
}

} // namespace camhead::hal::emu
