// System monitor model: XADC codes from the physics side, thresholds from the register map, alarms.
#include "camhead/hal/emu/sysmon_model.hpp"
#include "camhead/regs/panohead/sysmon.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;
namespace sm = camhead::regs::panohead::sysmon;

namespace {

const regs::IpCore& sysmonCore()
{
    return *regs::findDesign("panohead")->findIpCore("sysmon");
}

std::uint32_t alarm(SysmonModel& model)
{
    return *model.mmioRead(sm::ALARM::offset);
}

} // namespace

TEST_CASE("sysmon thresholds come out of reset with the register map's values", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    CHECK(*model.mmioRead(sm::TEMP_UPPER::offset) == 0xB5ED);
    CHECK(*model.mmioRead(sm::TEMP_LOWER::offset) == 0xA93A);
    CHECK(*model.mmioRead(sm::OT_UPPER::offset) == 0xCA3F);
    CHECK(*model.mmioRead(sm::VCCAUX_LOWER::offset) == 0x91EC);
    CHECK(SysmonModel::celsius(0xB5ED) == Approx(85.0).margin(0.1));
}

TEST_CASE("a nominal die reads 45 C and nominal supplies without alarms", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    CHECK(SysmonModel::celsius(*model.mmioRead(sm::TEMP::offset)) == Approx(45.0).margin(0.13));
    CHECK(SysmonModel::volts(*model.mmioRead(sm::VCCAUX::offset)) == Approx(1.8).margin(0.001));
    CHECK((*model.mmioRead(sm::VCCINT::offset) & 0xf) == 0); // 12 bits, left-justified
    CHECK(alarm(model) == 0);
}

TEST_CASE("the temperature alarm raises above TEMP_UPPER and clears only below TEMP_LOWER",
          "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    model.setTemperatureC(90);
    CHECK(sm::ALARM::TEMP::get(alarm(model)) == 1);
    CHECK(sm::ALARM::OVER_TEMP::get(alarm(model)) == 0);
    model.setTemperatureC(70); // between the thresholds: still alarmed
    CHECK(sm::ALARM::TEMP::get(alarm(model)) == 1);
    model.setTemperatureC(55);
    CHECK(sm::ALARM::TEMP::get(alarm(model)) == 0);
}

TEST_CASE("over-temperature follows OT_UPPER", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    model.setTemperatureC(130);
    CHECK(sm::ALARM::OVER_TEMP::get(alarm(model)) == 1);
    model.setTemperatureC(100);
    CHECK(sm::ALARM::OVER_TEMP::get(alarm(model)) == 0);
}

TEST_CASE("a supply outside its window alarms until it returns", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    model.setSupplyV(SysmonModel::Supply::vccint, 0.90);
    CHECK(alarm(model) == sm::ALARM::VCCINT::mask);
    model.setSupplyV(SysmonModel::Supply::vccint, 1.0);
    model.setSupplyV(SysmonModel::Supply::vccbram, 1.10);
    CHECK(alarm(model) == sm::ALARM::VCCBRAM::mask);
}

TEST_CASE("lowering a threshold re-evaluates the alarms at once", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    REQUIRE(model.mmioWrite(sm::VCCAUX_UPPER::offset, SysmonModel::supplyCode(1.7)));
    CHECK(sm::ALARM::VCCAUX::get(alarm(model)) == 1);
}

TEST_CASE("TEMP_MAX and TEMP_MIN track the extremes since power-up", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    model.setTemperatureC(70);
    model.setTemperatureC(20);
    model.setTemperatureC(40);
    CHECK(*model.mmioRead(sm::TEMP_MAX::offset) == SysmonModel::temperatureCode(70));
    CHECK(*model.mmioRead(sm::TEMP_MIN::offset) == SysmonModel::temperatureCode(20));
}

TEST_CASE("sysmon readings cannot be written from the bus", "[emu][sysmon]")
{
    SysmonModel model("sysmon", sysmonCore());
    auto status = model.mmioWrite(sm::TEMP::offset, 0);
    REQUIRE_FALSE(status);
    CHECK(status.error().message() == "TEMP is ro; write of 0x0 refused");
}
