// ADV7511 model: register file with HPD-reset semantics, DDC EDID reads, CSC and the virtual monitor.
#include "camhead/hal/emu/adv7511_model.hpp"

#include "camhead/hal/file_io.hpp"

#include <algorithm>

namespace camhead::hal::emu {

Result<VirtualMonitor> VirtualMonitor::fromFile(const std::filesystem::path& path)
{
    // A base block and at most 255 extensions (32 KiB): a board naming /dev/zero is
    // refused at that cap instead of growing without end.
    auto read = readFileLimited(path.string(), 128 * 256);
    if (!read)
        return fail(read.error().code(),
                    "the virtual monitor's EDID: " + read.error().message());
    std::vector<std::uint8_t> bytes = std::move(*read);
    if (bytes.empty() || bytes.size() % 128 != 0)
        return fail(Errc::parse, path.string() + ": " + std::to_string(bytes.size()) +
                                     " bytes is not a whole number of 128-byte EDID blocks");
    return VirtualMonitor(std::move(bytes));
}

void VirtualMonitor::plug(std::vector<std::uint8_t> edid)
{
    edid_ = std::move(edid);
    setConnected(true);
}

void VirtualMonitor::scheduleUnplug(std::uint64_t frame) { schedule_.emplace(frame, std::nullopt); }

void VirtualMonitor::schedulePlug(std::uint64_t frame, std::vector<std::uint8_t> edid)
{
    schedule_.emplace(frame, std::move(edid));
}

void VirtualMonitor::frameTick()
{
    ++frame_;
    auto [first, last] = schedule_.equal_range(frame_);
    for (auto it = first; it != last; ++it) {
        if (!it->second) {
            unplug();
        } else if (it->second->empty()) {
            plug();
        } else {
            plug(*it->second);
        }
    }
    schedule_.erase(first, last);
}

void VirtualMonitor::setConnected(bool connected)
{
    if (connected && connected_) { // a replug while plugged pulses HPD low first
        connected_ = false;
        for (auto& listener : listeners_)
            listener(false);
    }
    if (connected == connected_)
        return;
    connected_ = connected;
    for (auto& listener : listeners_)
        listener(connected);
}

// The EDID map: 256 bytes of the last DDC read at the programmed address.
class Adv7511Model::EdidMap final : public I2cDeviceModel {
public:
    EdidMap(Adv7511Model& chip, std::uint8_t address) : chip_(chip), address_(address) {}
    std::string modelName() const override { return chip_.modelName() + " EDID map"; }
    bool i2cAddressAck(I2cMessage::Direction) override
    {
        return (chip_.regs_[regEdidAddress] >> 1) == address_ && chip_.poweredUp() &&
               chip_.hotPlug();
    }
    Status i2cWrite(std::span<const std::uint8_t> bytes) override
    {
        if (bytes.size() > 1)
            return fail(Errc::refused, modelName() + ": the EDID map is read-only");
        if (bytes.size() == 1)
            pointer_ = bytes[0];
        return ok();
    }
    Status i2cRead(std::span<std::uint8_t> buffer) override
    {
        for (auto& byte : buffer) {
            byte = pointer_ < chip_.edidBuffer_.size() ? chip_.edidBuffer_[pointer_] : 0xff;
            pointer_ = static_cast<std::uint8_t>(pointer_ + 1);
        }
        return ok();
    }

private:
    Adv7511Model& chip_;
    std::uint8_t address_;
    std::uint8_t pointer_ = 0;
};

Adv7511Model::Adv7511Model(std::string name, I2cSegment& segment,
                           std::shared_ptr<VirtualMonitor> monitor)
    : name_(std::move(name)), segment_(segment), monitor_(std::move(monitor))
{
    resetRegisters();
    regs_[regEdidAddress] = 0x7e;
    if (monitor_)
        monitor_->onHotPlug([this](bool connected) { hotPlugChanged(connected); });
}

void Adv7511Model::resetRegisters()
{
    const auto keep = regs_;
    regs_.fill(0);
    for (std::uint8_t address : {std::uint8_t{0x43}, std::uint8_t{0x94}, std::uint8_t{0x95},
                                 std::uint8_t{0x96}, std::uint8_t{0x97}, std::uint8_t{0xd6}})
        regs_[address] = keep[address];
    regs_[0x00] = 0x14; // chip revision
    regs_[regPower] = 0x50; // powered down, [4] reserved set at reset
    regs_[0x16] = 0x00;
    regs_[0xaf] = 0x04;
    regs_[0xf5] = 0x75;
    regs_[0xf6] = 0x11;
    csc_.fill(0);
    edidValid_ = false;
}

bool Adv7511Model::i2cAddressAck(I2cMessage::Direction) { return true; }

bool Adv7511Model::writableWithoutHpd(std::uint8_t address) const
{
    return address == regPower || address == regEdidAddress ||
           (address >= 0x94 && address <= 0x97) || address == 0xd6;
}

Status Adv7511Model::i2cWrite(std::span<const std::uint8_t> bytes)
{
    if (bytes.empty())
        return ok();
    pointer_ = bytes[0];
    for (std::size_t i = 1; i < bytes.size(); ++i) {
        const std::uint8_t address = pointer_++;
        const std::uint8_t value = bytes[i];
        if (address == 0x00 || address == regStatus || address == regDdcState ||
            address == 0xf5 || address == 0xf6)
            return fail(Errc::refused,
                        modelName() + ": register " + hex(address, 2) + " is read-only");
        if (!hotPlug() && !writableWithoutHpd(address))
            continue; // held in reset while HPD is low: the write is lost
        if (address == regInterrupt0 || address == 0x97) {
            regs_[address] &= static_cast<std::uint8_t>(~value);
            continue;
        }
        const std::uint8_t before = regs_[address];
        regs_[address] = value;
        if (address == regPower && (before & 0x40) && !(value & 0x40) && hotPlug())
            readEdidSegment(); // power-up with a monitor: the chip reads the EDID
        if (address == regEdidSegment && poweredUp() && hotPlug())
            readEdidSegment();
        if (address == regEdidAddress)
            edidAddressChanged();
        if (address == 0x1a && (before & 0x20) && !(value & 0x20))
            for (std::size_t c = 0; c < 12; ++c)
                csc_[c] = ((regs_[0x18 + 2 * c] & 0x1f) << 8) | regs_[0x19 + 2 * c];
        if (address >= 0x18 && address <= 0x2f && !(regs_[0x1a] & 0x20)) {
            const std::size_t c = (address - 0x18) / 2;
            csc_[c] = ((regs_[0x18 + 2 * c] & 0x1f) << 8) | regs_[0x19 + 2 * c];
        }
    }
    return ok();
}

Status Adv7511Model::i2cRead(std::span<std::uint8_t> buffer)
{
    for (auto& byte : buffer) {
        std::uint8_t value = regs_[pointer_];
        if (pointer_ == regStatus) {
            value = static_cast<std::uint8_t>(value & 0x1f);
            if (hotPlug())
                value |= 0x40;
            if (hotPlug() && poweredUp())
                value |= 0x20;
        }
        if (pointer_ == regDdcState)
            value = (poweredUp() && edidValid_) ? 2 : 0;
        byte = value;
        ++pointer_;
    }
    return ok();
}

void Adv7511Model::edidAddressChanged()
{
    const std::uint8_t address = regs_[regEdidAddress] >> 1;
    if (edidMaps_.contains(address))
        return;
    auto map = std::make_shared<EdidMap>(*this, address);
    // An address already used on the bus is a board bug the chip would show
    // as a collision; the map then never answers.
    if (segment_.attach(address, map))
        edidMaps_.emplace(address, std::move(map));
}

void Adv7511Model::readEdidSegment()
{
    const std::size_t segment = regs_[regEdidSegment];
    const auto& edid = monitor_->edid();
    edidBuffer_.assign(256, 0xff);
    for (std::size_t i = 0; i < 256 && segment * 256 + i < edid.size(); ++i)
        edidBuffer_[i] = edid[segment * 256 + i];
    edidValid_ = true;
    setInterrupt(0x04);
}

void Adv7511Model::setInterrupt(std::uint8_t bits) { regs_[regInterrupt0] |= bits; }

void Adv7511Model::hotPlugChanged(bool connected)
{
    if (!connected) {
        resetRegisters();
        setInterrupt(0xc0); // HPD and monitor sense changed
        return;
    }
    setInterrupt(0xc0);
    if (poweredUp())
        readEdidSegment();
}

std::string Adv7511Model::outputProblem() const
{
    if (!hotPlug())
        return "no monitor: HPD is low";
    if (!poweredUp())
        return "powered down (0x41[6] set)";
    struct Fixed {
        std::uint8_t address, mask, value;
    };
    // ADI's required settings (programming guide "fixed registers that must be set").
    static constexpr Fixed fixed[] = {{0x98, 0xff, 0x03}, {0x9a, 0xe0, 0xe0}, {0x9c, 0xff, 0x30},
                                      {0x9d, 0x03, 0x01}, {0xa2, 0xff, 0xa4}, {0xa3, 0xff, 0xa4},
                                      {0xe0, 0xff, 0xd0}, {0xf9, 0xff, 0x00}};
    for (const auto& f : fixed)
        if ((regs_[f.address] & f.mask) != f.value)
            return "fixed register " + hex(f.address, 2) + " is " + hex(regs_[f.address], 2) +
                   ", the datasheet requires " + hex(f.value, 2) + " (mask " + hex(f.mask, 2) + ")";
    const unsigned inputId = regs_[0x15] & 0x0f;
    if (inputId != 0 && inputId != 1)
        return "input id " + std::to_string(inputId) +
               " (0x15[3:0]) is not modelled; use 0 (RGB/YCbCr 4:4:4) or 1 (YCbCr 4:2:2)";
    if (((regs_[0x16] >> 4) & 3) != 3)
        return "input colour depth 0x16[5:4] is not 8 bits (11b)";
    const bool outputYcbcr = regs_[0x16] & 0x01;
    const bool cscOn = regs_[0x18] & 0x80;
    if (inputId == 1 && !outputYcbcr && !cscOn)
        return "YCbCr 4:2:2 input to an RGB output without colour space conversion (0x18[7])";
    if (regs_[0x1a] & 0x20)
        return "CSC coefficient update (0x1a[5]) still set";
    return {};
}

std::array<int, 3> Adv7511Model::convert(std::array<int, 3> in) const
{
    if (!(regs_[0x18] & 0x80))
        return in;
    const unsigned mode = (regs_[0x18] >> 5) & 3;
    const int scale = mode == 0 ? 1 : (mode == 1 ? 2 : 4);
    auto coefficient = [this](std::size_t c) {
        const int raw = csc_[c];
        return raw >= 4096 ? raw - 8192 : raw; // 13-bit two's complement
    };
    std::array<int, 3> out{};
    for (std::size_t row = 0; row < 3; ++row) {
        const long long sum = static_cast<long long>(coefficient(row * 4)) * in[0] +
                              static_cast<long long>(coefficient(row * 4 + 1)) * in[1] +
                              static_cast<long long>(coefficient(row * 4 + 2)) * in[2];
        const long long value = (sum / 4096 + coefficient(row * 4 + 3)) * scale;
        out[row] = static_cast<int>(std::clamp<long long>(value, 0, 4095));
    }
    return out;
}

} // namespace camhead::hal::emu
