// The libusb-1.0 host backend: device matching arguments, and a real head on the bus ([hw]).
#include "camhead/usb/host_client.hpp"
#include "camhead/usb/libusb_transport.hpp"

#include <catch2/catch.hpp>

#include <cstdlib>

using namespace camhead;
using namespace camhead::usb;

TEST_CASE("--usb takes VID:PID in hex or a serial number", "[usb][libusb]")
{
    auto ids = DeviceMatch::parse("1d6b:0104");
    REQUIRE(ids);
    CHECK(*ids->vendor == 0x1d6b);
    CHECK(*ids->product == 0x0104);
    CHECK(ids->describe() == "1d6b:0104");
    auto serial = DeviceMatch::parse("CH0042");
    REQUIRE(serial);
    CHECK_FALSE(serial->vendor);
    CHECK(serial->describe() == "serial CH0042");
    CHECK(DeviceMatch::parse("").value().describe() == "any camhead head");
    CHECK(DeviceMatch::parse("1d6b:01x4").error().message() ==
          "--usb 1d6b:01x4: VID:PID must be two 4-digit hex numbers");
    CHECK(DeviceMatch::parse("1:2").error().message() ==
          "--usb 1:2: neither VID:PID (1d6b:0104) nor a serial number");
}

TEST_CASE("a serial no attached head has is not found, or libusb says why it cannot look", "[usb][libusb]")
{
    auto t = LibusbTransport::open(*DeviceMatch::parse("no-such-camhead-serial"), 100);
    REQUIRE_FALSE(t);
    const bool notFound = t.error().code() == Errc::not_found &&
                          t.error().message().starts_with("no USB device with the camhead interface matches "
                                                          "serial no-such-camhead-serial");
    const bool noUsb = t.error().code() == Errc::io && t.error().message().starts_with("libusb");
    CHECK((notFound || noUsb));
}

TEST_CASE("a real head answers INFO, STATUS and a register read over libusb", "[.][usb][libusb][hw]")
{
    const char* match = std::getenv("CAMHEAD_USB_DEVICE");
    if (!match) {
        WARN("CAMHEAD_USB_DEVICE=VID:PID|SERIAL not set; skipped");
        return;
    }
    auto parsed = DeviceMatch::parse(match);
    REQUIRE(parsed);
    auto transport = LibusbTransport::open(*parsed);
    REQUIRE(transport);
    HostClient client(**transport);
    auto info = client.info();
    REQUIRE(info);
    CHECK((*info)["protocol"] == "1");
    auto status = client.status();
    REQUIRE(status);
    CHECK(status->count("pl_design_id") == 1);
    auto id = client.readRegister("sysid.DESIGN_ID");
    REQUIRE(id);
    CHECK(id->value != 0);
    CHECK_FALSE(client.writeRegister("sysid.DESIGN_ID", 0));
}
