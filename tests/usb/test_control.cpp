// The control channel end to end: the emulated head's registers through the emulated USB link,
// with the diagnostics CLI's refusals, stalls, timeouts and unplug.
#include "usb_fixture.hpp"

using namespace camhead;
using namespace camhead::usb;
using camhead::test::UsbRig;

TEST_CASE("INFO and STATUS describe the head and its live PL identity", "[usb][control]")
{
    UsbRig rig;
    auto info = rig.client->info();
    REQUIRE(info);
    CHECK((*info)["protocol"] == "1");
    CHECK((*info)["board"] == "emu-ring8");
    CHECK((*info)["design"] == "panohead");
    CHECK((*info)["serial"] == "EMU0001");
    CHECK((*info)["update"] == "0");
    rig.service->setStatusLines([] { return std::vector<std::pair<std::string, std::string>>{{"frames", "42"}}; });
    auto status = rig.client->status();
    REQUIRE(status);
    CHECK((*status)["mode"] == "normal");
    CHECK((*status)["unlocked"] == "0");
    CHECK((*status)["pl_design_id"] == "0x50414e01");
    CHECK((*status)["frames"] == "42");
}

TEST_CASE("registers and fields read through the design's register table", "[usb][control]")
{
    UsbRig rig;
    auto id = rig.client->readRegister("sysid.DESIGN_ID");
    REQUIRE(id);
    CHECK(id->value == 0x50414e01);
    CHECK(id->address == rig.head->design().findInstance("sysid")->base + 0x4);
    CHECK(id->access == static_cast<std::uint8_t>(regs::Access::ro));
    REQUIRE(rig.head->model("camrx0")->hwSetField("CTRL", "TEST_PATTERN", 2));
    auto field = rig.client->readRegister("camrx0.CTRL.TEST_PATTERN");
    REQUIRE(field);
    CHECK(field->value == 2);
    CHECK(field->width == rig.head->design().findIpCore("camrx")->findRegister("CTRL")->findField("TEST_PATTERN")->width);
}

TEST_CASE("unknown instances, registers and fields are named in the refusal", "[usb][control]")
{
    UsbRig rig;
    auto bad = rig.client->readRegister("camrx9.CTRL");
    REQUIRE_FALSE(bad);
    CHECK(bad.error().code() == Errc::not_found);
    CHECK(bad.error().message() ==
          "REG_READ refused by the head (unknown register): design panohead has no instance \"camrx9\"");
    CHECK_THAT(rig.client->readRegister("sysid.NOPE").error().message(),
               Catch::EndsWith("sysid (sysid) has no register \"NOPE\""));
    CHECK_THAT(rig.client->readRegister("sysid.CTRL.NOPE").error().message(),
               Catch::EndsWith("sysid.CTRL has no field \"NOPE\""));
    CHECK_THAT(rig.client->readRegister("sysid").error().message(),
               Catch::EndsWith("\"sysid\" is not INSTANCE.REGISTER[.FIELD]"));
}

TEST_CASE("writes need UNLOCK with the right key, and read-only registers are refused anyway", "[usb][control]")
{
    UsbRig rig;
    auto locked = rig.client->writeRegister("sysid.SCRATCH", 0x12345678);
    REQUIRE_FALSE(locked);
    CHECK(locked.error().code() == Errc::refused);
    CHECK_THAT(locked.error().message(), Catch::Contains("the head is locked (UNLOCK first)"));
    CHECK(*rig.head->model("sysid")->peek("SCRATCH") == 0);

    auto wrongKey = rig.client->exchange(Selector::unlock, Bytes{1, 2, 3, 4});
    REQUIRE_FALSE(wrongKey);
    CHECK_THAT(wrongKey.error().message(), Catch::Contains("UNLOCK: wrong key"));

    REQUIRE(rig.client->unlock());
    auto written = rig.client->writeRegister("sysid.SCRATCH", 0x12345678);
    REQUIRE(written);
    CHECK(written->value == 0x12345678); // the read-back
    CHECK(*rig.head->model("sysid")->peek("SCRATCH") == 0x12345678);

    auto ro = rig.client->writeRegister("sysid.DESIGN_ID", 0);
    REQUIRE_FALSE(ro);
    CHECK(ro.error().message() ==
          "REG_WRITE refused by the head (read-only): sysid.DESIGN_ID is read-only (ro): write refused");
    CHECK(*rig.head->model("sysid")->peek("DESIGN_ID") == 0x50414e01);

    REQUIRE(rig.client->lock());
    CHECK_FALSE(rig.client->writeRegister("sysid.SCRATCH", 1));
    CHECK(*rig.head->model("sysid")->peek("SCRATCH") == 0x12345678);
}

TEST_CASE("a field write changes only its field; a value wider than the field is refused", "[usb][control]")
{
    UsbRig rig;
    REQUIRE(rig.client->unlock());
    REQUIRE(rig.head->model("camrx0")->hwSet("CTRL", 0));
    REQUIRE(rig.client->writeRegister("camrx0.CTRL.ENABLE", 1));
    auto set = rig.client->writeRegister("camrx0.CTRL.TEST_PATTERN", 1);
    REQUIRE(set);
    CHECK(set->value == 1);
    const auto* ctrl = rig.head->design().findIpCore("camrx")->findRegister("CTRL");
    const std::uint32_t word = *rig.head->model("camrx0")->peek("CTRL");
    CHECK(ctrl->findField("ENABLE")->extract(word) == 1);
    CHECK(ctrl->findField("TEST_PATTERN")->extract(word) == 1);
    auto wide = rig.client->writeRegister("camrx0.CTRL.ENABLE", 2);
    REQUIRE_FALSE(wide);
    CHECK(wide.error().code() == Errc::invalid_argument);
    CHECK_THAT(wide.error().message(), Catch::EndsWith("0x2 does not fit camrx0.CTRL.ENABLE (1 bits)"));
}

TEST_CASE("a W1C field write clears only that bit", "[usb][control]")
{
    UsbRig rig;
    REQUIRE(rig.client->unlock());
    const auto* irq = rig.head->design().findIpCore("sysid")->findRegister("IRQ_STATUS");
    const std::uint32_t both = irq->findField("FRAME_SYNC")->mask() | irq->findField("CAMRX_ERR")->mask();
    REQUIRE(rig.head->model("sysid")->hwSet("IRQ_STATUS", both));
    auto cleared = rig.client->writeRegister("sysid.IRQ_STATUS.FRAME_SYNC", 1);
    REQUIRE(cleared);
    CHECK(*rig.head->model("sysid")->peek("IRQ_STATUS") == irq->findField("CAMRX_ERR")->mask());
}

TEST_CASE("write-only registers refuse reads; read-to-clear ones refuse writes", "[usb][control]")
{
    UsbRig rig;
    auto wo = rig.client->readRegister("stitcher.RESPONSE_DATA");
    REQUIRE_FALSE(wo);
    CHECK_THAT(wo.error().message(), Catch::Contains("(write-only): stitcher.RESPONSE_DATA is write-only"));
    REQUIRE(rig.head->model("scanout")->hwSet("UNDERRUN_COUNT", 5));
    auto value = rig.client->readRegister("scanout.UNDERRUN_COUNT");
    REQUIRE(value);
    CHECK(value->value == 5);
    CHECK(value->access == static_cast<std::uint8_t>(regs::Access::rc)); // the host notes the clear
    CHECK(*rig.head->model("scanout")->peek("UNDERRUN_COUNT") == 0);
    REQUIRE(rig.client->unlock());
    CHECK(rig.client->writeRegister("scanout.UNDERRUN_COUNT", 1).error().message() ==
          "REG_WRITE refused by the head (read-only): scanout.UNDERRUN_COUNT is read-only (rc): write refused");
}

TEST_CASE("an unknown selector is refused and DFU selectors need update mode", "[usb][control]")
{
    UsbRig rig;
    auto unknown = rig.client->exchange(static_cast<Selector>(0x7e));
    REQUIRE_FALSE(unknown);
    CHECK(unknown.error().code() == Errc::unsupported);
    auto dfu = rig.client->dfuStatus();
    REQUIRE_FALSE(dfu);
    CHECK_THAT(dfu.error().message(), Catch::Contains("not in update mode"));
    REQUIRE(rig.client->unlock());
    CHECK_THAT(rig.client->enterUpdate().error().message(), Catch::Contains("this head has no update target"));
}

TEST_CASE("a stalled request fails with a stall and the next one works", "[usb][control]")
{
    UsbRig rig;
    rig.link->arm(EmuTransport::Kind::control, rig.link->controlCount(), EmuTransport::Fault::stall);
    auto stalled = rig.client->readRegister("sysid.DESIGN_ID");
    REQUIRE_FALSE(stalled);
    CHECK(stalled.error().code() == Errc::io);
    CHECK_THAT(stalled.error().message(), Catch::Contains("REG_READ: emulated usb link: control request 0x01 stalled"));
    CHECK(rig.client->readRegister("sysid.DESIGN_ID"));
}

TEST_CASE("the head stalls a command frame whose crc is wrong", "[usb][control]")
{
    UsbRig rig;
    rig.link->arm(EmuTransport::Kind::control, rig.link->controlCount(), EmuTransport::Fault::corrupt);
    auto bad = rig.client->readRegister("sysid.DESIGN_ID");
    REQUIRE_FALSE(bad);
    CHECK_THAT(bad.error().message(), Catch::Contains("stalled (request frame: crc32"));
    // No reply is pending after a stalled command: a bare REPLY stalls too.
    CHECK_FALSE(rig.link->controlIn(static_cast<std::uint8_t>(Request::reply), 0, 1024));
    CHECK(rig.client->readRegister("sysid.DESIGN_ID"));
}

TEST_CASE("a corrupted reply is caught by its crc on the host", "[usb][control]")
{
    UsbRig rig;
    rig.link->arm(EmuTransport::Kind::control, rig.link->controlCount() + 1, EmuTransport::Fault::corrupt);
    auto bad = rig.client->readRegister("sysid.DESIGN_ID");
    REQUIRE_FALSE(bad);
    CHECK(bad.error().code() == Errc::parse);
    CHECK_THAT(bad.error().message(), Catch::Contains("reply frame: crc32"));
}

TEST_CASE("a timeout is reported as one and a lost reply can be fetched again", "[usb][control]")
{
    UsbRig rig;
    REQUIRE(rig.client->unlock());
    rig.link->arm(EmuTransport::Kind::control, rig.link->controlCount() + 1, EmuTransport::Fault::timeout, true);
    auto lost = rig.client->writeRegister("sysid.SCRATCH", 0xabcd);
    REQUIRE_FALSE(lost);
    CHECK(lost.error().code() == Errc::timeout);
    CHECK(*rig.head->model("sysid")->peek("SCRATCH") == 0xabcd); // the write itself happened
    auto again = rig.link->controlIn(static_cast<std::uint8_t>(Request::reply), 0, 1024);
    REQUIRE(again);
    CHECK(decodeReply(*again)->code == Code::ok);
}

TEST_CASE("unplug is reported cleanly and locks the head again", "[usb][control]")
{
    UsbRig rig;
    REQUIRE(rig.client->unlock());
    rig.link->arm(EmuTransport::Kind::control, rig.link->controlCount(), EmuTransport::Fault::unplug);
    auto gone = rig.client->readRegister("sysid.DESIGN_ID");
    REQUIRE_FALSE(gone);
    CHECK(gone.error().code() == Errc::device_gone);
    CHECK_THAT(gone.error().message(), Catch::Contains("device unplugged"));
    CHECK(rig.client->status().error().code() == Errc::device_gone);
    CHECK_FALSE(rig.service->unlocked());
    rig.link->replug();
    CHECK(rig.client->readRegister("sysid.DESIGN_ID"));
    CHECK_THAT(rig.client->writeRegister("sysid.SCRATCH", 1).error().message(), Catch::Contains("locked"));
}
