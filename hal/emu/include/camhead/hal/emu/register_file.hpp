// A register file built from a generated register map, with access semantics.
#pragma once

#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/regs/regmap.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace camhead::hal::emu {

// Reset values, ro/wo/rc/w1c behaviour and unmapped offsets come from the same
// register map the drivers use. IP models derive from it and react to writes
// in onWrite(); the physics side sets read-only state with hwSet().
class RegisterFileModel : public MmioDeviceModel {
public:
    RegisterFileModel(std::string instanceName, const regs::IpCore& ip);

    const std::string& instanceName() const { return instanceName_; }
    const regs::IpCore& ip() const { return ip_; }

    // Every register back to its reset value.
    void reset();

    // Physics side: set a register's value regardless of its access class.
    Status hwSet(std::string_view reg, std::uint32_t value);
    Status hwSetField(std::string_view reg, std::string_view field, std::uint32_t value);
    // Current value without read side effects.
    Result<std::uint32_t> peek(std::string_view reg) const;

    Result<std::uint32_t> mmioRead(std::uint64_t offset) final;
    Status mmioWrite(std::uint64_t offset, std::uint32_t value) final;

protected:
    // Called after a write has been applied; `before` is the previous value.
    // Returning an error refuses the write (the value is restored).
    virtual Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after);
    // Called before a read, so a model can refresh live state.
    virtual void onRead(const regs::Register& reg);

    std::uint32_t& value(const regs::Register& reg);

private:
    Result<std::size_t> indexOf(std::string_view reg) const;
    const regs::Register* atOffset(std::uint64_t offset, std::size_t& index) const;

    std::string instanceName_;
    const regs::IpCore& ip_;
    std::vector<std::uint32_t> values_;
};

} // namespace camhead::hal::emu
