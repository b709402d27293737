// Emulated register files follow the access classes of the register map.
#include "camhead/hal/emu/register_file.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;

namespace {

constexpr regs::Field ctrlFields[] = {
    {"ENABLE", 0, 1, "enable", {}, regs::Access::rw},
    {"MODE", 4, 2, "mode", {}, regs::Access::rw},
    {"START", 8, 1, "self-clearing start strobe", {}, regs::Access::wo},
    {"BUSY", 9, 1, "busy status", {}, regs::Access::ro},
};
constexpr regs::Register testRegisters[] = {
    {"ID", 0x00, regs::Access::ro, 0xcafe0001, "identity", {}},
    {"CTRL", 0x04, regs::Access::rw, 0x00000010, "control", ctrlFields},
    {"IRQ", 0x08, regs::Access::w1c, 0, "irq status", {}},
    {"COUNT", 0x0c, regs::Access::rc, 0, "events since last read", {}},
    {"KICK", 0x10, regs::Access::wo, 0, "doorbell", {}},
};
constexpr regs::IpCore testIp{"testip", "a test core", 0x100, testRegisters};

// A model with a side effect: writing KICK counts into COUNT.
class KickModel final : public RegisterFileModel {
public:
    KickModel() : RegisterFileModel("test0", testIp) {}
    int kicks = 0;

private:
    Status onWrite(const regs::Register& reg, std::uint32_t, std::uint32_t after) override
    {
        if (reg.name == "KICK") {
            if (after == 0xdead)
                return fail(Errc::refused, "KICK value 0xdead is not modelled");
            ++kicks;
            return hwSet("COUNT", *peek("COUNT") + 1);
        }
        return ok();
    }
};

} // namespace

TEST_CASE("registers start at their reset values", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    CHECK(*window.read32(0x00) == 0xcafe0001);
    CHECK(*window.read32(0x04) == 0x10);
}

TEST_CASE("a write to a read-only register is refused and changes nothing", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    auto status = window.write32(0x00, 1);
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::refused);
    CHECK(status.error().message() == "test0: ID is ro; write of 0x1 refused");
    CHECK(*window.read32(0x00) == 0xcafe0001);
}

TEST_CASE("w1c bits clear only where ones are written", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    REQUIRE(model.hwSet("IRQ", 0b1011));
    REQUIRE(window.write32(0x08, 0b0010));
    CHECK(*window.read32(0x08) == 0b1001);
}

TEST_CASE("rc registers clear on read and wo registers read as zero", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    REQUIRE(window.write32(0x10, 1));
    REQUIRE(window.write32(0x10, 2));
    CHECK(*window.read32(0x0c) == 2);
    CHECK(*window.read32(0x0c) == 0);
    CHECK(*window.read32(0x10) == 0);
    CHECK(model.kicks == 2);
}

TEST_CASE("a model can refuse a write it does not model; the value is restored", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    auto status = window.write32(0x10, 0xdead);
    REQUIRE_FALSE(status);
    CHECK(status.error().message() == "test0: KICK value 0xdead is not modelled");
    CHECK(model.kicks == 0);
}

TEST_CASE("an access to an offset without a register is refused", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    auto value = window.read32(0x40);
    REQUIRE_FALSE(value);
    CHECK(value.error().message() ==
          "test0: read of unmapped offset 0x040 (no testip register there)");
}

TEST_CASE("the window logs every access with its outcome", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    REQUIRE(window.write32(0x04, 0x31));
    (void)window.write32(0x00, 0);
    REQUIRE(window.read32(0x04));
    (void)window.read32(0x102); // refused by the HAL, never reaches the model
    const auto& log = window.log();
    REQUIRE(log.size() == 3);
    CHECK((log[0].kind == MmioAccess::Kind::write && log[0].offset == 0x04 && log[0].ok));
    CHECK((log[1].kind == MmioAccess::Kind::write && !log[1].ok));
    CHECK((log[2].kind == MmioAccess::Kind::read && log[2].value == 0x31));
}

TEST_CASE("fields insert and extract within their bits", "[emu][mmio]")
{
    KickModel model;
    REQUIRE(model.hwSetField("CTRL", "MODE", 3));
    CHECK(*model.peek("CTRL") == 0x30);
    CHECK(ctrlFields[1].extract(0x3f) == 3);
    CHECK_FALSE(model.hwSetField("CTRL", "NOPE", 1));
}

TEST_CASE("field classes apply inside a read-write register", "[emu][mmio]")
{
    KickModel model;
    EmuMmioWindow window("test0", 0x100, 0x43c00000, model);
    REQUIRE(model.hwSetField("CTRL", "BUSY", 1));
    REQUIRE(window.write32(0x04, 0x101)); // ENABLE | START, BUSY written 0
    CHECK(*window.read32(0x04) == 0x201); // START self-cleared, BUSY kept by hardware
}
