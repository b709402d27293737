// Emulated I2C: device models by address, muxed segments, bus time, faults.
#pragma once

#include "camhead/hal/emu/virtual_clock.hpp"
#include "camhead/hal/i2c.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace camhead::hal::emu {

// The bus side of an emulated I2C device (register pointer, auto-increment and
// so on are the model's business).
class I2cDeviceModel {
public:
    virtual ~I2cDeviceModel() = default;
    virtual std::string modelName() const = 0;
    // Address phase. false means the address is not acknowledged (absent,
    // unpowered, held in reset).
    virtual bool i2cAddressAck(I2cMessage::Direction direction) = 0;
    // Data phases of one message. An error is reported to the master as-is
    // (a model refusing a sequence it does not model uses Errc::refused).
    virtual Status i2cWrite(std::span<const std::uint8_t> bytes) = 0;
    virtual Status i2cRead(std::span<std::uint8_t> buffer) = 0;
    // STOP condition at the end of a transfer.
    virtual void i2cStop() {}
};

// What a fault hook may do to one message instead of (or on top of) the model.
enum class I2cFault : std::uint8_t {
    none,        // let the model answer
    no_response, // address not acknowledged
    nack,        // address acknowledged, first data byte not acknowledged
    stuck_sda,   // SDA held low: this and every later transfer times out until recoverBus()
    corrupt_read // the model answers, the master reads inverted bits
};
using I2cFaultHook = std::function<I2cFault(const I2cMessage& message)>;

class I2cMuxModel;

// One electrical bus segment: devices by address plus muxes hanging off it.
class I2cSegment {
public:
    explicit I2cSegment(std::string name, const I2cSegment* parent = nullptr)
        : name_(std::move(name)), parent_(parent)
    {
    }

    const std::string& name() const { return name_; }
    // A mux channel's parent is the segment the mux is attached to.
    void setParent(const I2cSegment* parent) { parent_ = parent; }

    // Refused when the address is taken on this segment or any segment above
    // it (they are electrically the same bus when the mux channel is on).
    Status attach(std::uint8_t address, std::shared_ptr<I2cDeviceModel> model);
    Status attachMux(std::uint8_t address, std::shared_ptr<I2cMuxModel> mux);
    Status setFaultHook(std::uint8_t address, I2cFaultHook hook);

    struct Responder {
        I2cDeviceModel* model;
        I2cFaultHook* hook;
        std::string where; // "i2c-0/mux70.ch3"
    };
    // Every device answering `address` right now (through enabled channels).
    void collectResponders(std::uint8_t address, std::vector<Responder>& out) const;
    struct Entry {
        std::string segment;
        std::uint8_t address;
        std::string model;
    };
    // Every device on this segment and below, for inventories.
    void listDevices(std::vector<Entry>& out) const;
    bool addressUsedHereOrAbove(std::uint8_t address) const;

private:
    struct Slot {
        std::shared_ptr<I2cDeviceModel> model;
        std::shared_ptr<I2cMuxModel> mux; // set when the device is a mux
        I2cFaultHook hook;
    };
    std::string name_;
    const I2cSegment* parent_;
    std::map<std::uint8_t, Slot> slots_;
};

// A mux model exposes downstream segments enabled by its control register.
class I2cMuxModel : public I2cDeviceModel {
public:
    virtual std::size_t channelCount() const = 0;
    virtual bool channelEnabled(std::size_t channel) const = 0;
    virtual I2cSegment& channel(std::size_t channel) = 0;
    virtual const I2cSegment& channel(std::size_t channel) const = 0;
};

// Bus time of one transfer: each START/repeated START and STOP costs one bit
// time, every address and data byte nine (eight bits plus ACK).
std::uint64_t i2cTransferBits(std::span<const I2cMessage> messages);

class EmuI2cBus final : public I2cBus {
public:
    EmuI2cBus(std::string name, std::uint32_t clockHz, VirtualClock& clock);

    std::uint32_t clockHz() const { return clockHz_; }
    I2cSegment& root() { return root_; }
    const I2cSegment& root() const { return root_; }

    // Accounting since construction.
    Nanos busyTime() const { return busyTime_; }
    std::uint64_t bitCount() const { return bits_; }
    std::uint64_t transferCount() const { return transfers_; }

    // Nine SCL pulses and a STOP: releases a stuck SDA.
    void recoverBus();
    bool stuck() const { return stuck_; }

    // Timeout a master waits on a stuck bus before giving up.
    static constexpr Nanos stuckTimeout{std::chrono::milliseconds(25)};

private:
    Status doTransfer(std::span<I2cMessage> messages) override;
    Status runMessage(I2cMessage& message, std::uint64_t& bits);
    void spend(std::uint64_t bits);

    std::uint32_t clockHz_;
    VirtualClock& clock_;
    I2cSegment root_;
    Nanos busyTime_{0};
    std::uint64_t bits_ = 0;
    std::uint64_t transfers_ = 0;
    bool stuck_ = false;
};

} // namespace camhead::hal::emu
