// camhead-diag --usb: the command layer over the emulated USB link against the head's service
// on an emulated head's register windows (status golden, reads, writes, refusals, faults).
#include "../usb/usb_fixture.hpp"
#include "camhead/usb/libusb_transport.hpp"
#include "usb_cmd.hpp"

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

using camhead::diag::runUsb;
using camhead::diag::UsbIo;
using camhead::test::UsbRig;
using camhead::usb::EmuTransport;

namespace {

struct Run {
    int code = -1;
    std::string out, err;
    std::vector<std::string> asked;
};

// One camhead-diag --usb command on the rig's link; `answer` is the user's reply to a prompt.
Run usbCmd(UsbRig& rig, std::vector<std::string> args, bool answer = true, bool json = false)
{
    std::ostringstream out, err;
    Run run;
    UsbIo io{out, err, json, [&](const std::string& what) {
                 run.asked.push_back(what);
                 return answer;
             }};
    run.code = runUsb(*rig.link, args, io);
    run.out = out.str();
    run.err = err.str();
    return run;
}

std::uint32_t hwRead(UsbRig& rig, const std::string& instance, std::uint32_t offset)
{
    auto window = rig.head->window(instance);
    REQUIRE(window);
    auto value = (*window)->read32(offset);
    REQUIRE(value);
    return *value;
}

std::string readFile(const std::string& path)
{
    std::ifstream in(path);
    REQUIRE(in);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

const camhead::regs::Register& pixelFormat(UsbRig& rig)
{
    const auto* reg = rig.head->design().findInstance("camrx0")->ip->findRegister("PIXEL_FORMAT");
    REQUIRE(reg);
    return *reg;
}

} // namespace

TEST_CASE("diag --usb status: the head's INFO and STATUS as key=value lines (golden)", "[diag][usb]")
{
    UsbRig rig;
    rig.service->setStatusLines([] {
        return std::vector<std::pair<std::string, std::string>>{{"frames", "90"}, {"state", "streaming"}};
    });
    const Run run = usbCmd(rig, {"status"});
    INFO(run.err);
    REQUIRE(run.code == 0);
    CHECK(run.err.empty());
    CHECK(run.out == readFile(std::string(CAMHEAD_SOURCE_DIR) + "/tests/diag/golden/usb_status.txt"));

    const Run json = usbCmd(rig, {"status"}, true, true);
    REQUIRE(json.code == 0);
    const auto doc = nlohmann::json::parse(json.out);
    CHECK(doc["device"] == "emulated usb link");
    CHECK(doc["info"]["design"] == "panohead");
    CHECK(doc["status"]["frames"] == "90");
}

TEST_CASE("diag --usb regs read: registers in hex, fields with their enum names", "[diag][usb]")
{
    UsbRig rig;
    const auto& reg = pixelFormat(rig);
    auto window = rig.head->window("camrx0");
    REQUIRE(window);
    REQUIRE((*window)->write32(reg.offset, reg.findField("FORMAT")->insert(reg.findField("BAYER_ORDER")->insert(0, 3), 1)));

    Run run = usbCmd(rig, {"regs", "read", "camrx0.PIXEL_FORMAT.FORMAT"});
    REQUIRE(run.code == 0);
    CHECK(run.out == "1 (RAW10)\n");
    run = usbCmd(rig, {"regs", "read", "camrx0.PIXEL_FORMAT.BAYER_ORDER"});
    REQUIRE(run.code == 0);
    CHECK(run.out == "3 (BGGR)\n");
    run = usbCmd(rig, {"regs", "read", "camrx0.PIXEL_FORMAT"});
    REQUIRE(run.code == 0);
    CHECK(run.out == camhead::hex(hwRead(rig, "camrx0", reg.offset), 8) + "\n");
    run = usbCmd(rig, {"regs", "read", "sysid.DESIGN_ID"});
    REQUIRE(run.code == 0);
    CHECK(run.out == camhead::hex(rig.head->design().id, 8) + "\n");

    run = usbCmd(rig, {"regs", "read", "camrx0.PIXEL_FORMAT.FORMAT"}, true, true);
    REQUIRE(run.code == 0);
    const auto doc = nlohmann::json::parse(run.out);
    CHECK(doc["value"] == 1);
    CHECK(doc["enum"] == "RAW10");
    CHECK(doc["access"] == "rw");
    CHECK(doc["address"] == rig.head->design().findInstance("camrx0")->base + reg.offset);

    // Unknown names: the head names what it does not know; exit 1.
    run = usbCmd(rig, {"regs", "read", "camrx0.NOPE"});
    CHECK(run.code == 1);
    CHECK(run.err.find("no register \"NOPE\"") != std::string::npos);
    run = usbCmd(rig, {"regs", "read", "camrx9.CTRL"});
    CHECK(run.code == 1);
    CHECK(run.err.find("no instance \"camrx9\"") != std::string::npos);
}

TEST_CASE("diag --usb regs write: unlock, enum name resolved on the host, read-back, locked again", "[diag][usb]")
{
    UsbRig rig;
    const auto& reg = pixelFormat(rig);
    const Run run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT.FORMAT", "RAW12"});
    INFO(run.err);
    REQUIRE(run.code == 0);
    CHECK(run.out == "2 (RAW12)\n");
    CHECK(reg.findField("FORMAT")->extract(hwRead(rig, "camrx0", reg.offset)) == 2);
    REQUIRE(run.asked.size() == 1);
    CHECK(run.asked[0].find("camrx0.PIXEL_FORMAT.FORMAT") != std::string::npos);
    CHECK(run.asked[0].find("= 0x2") != std::string::npos);
    // Logged like every other write path.
    CHECK(run.err.find("camhead-diag: write camrx0.PIXEL_FORMAT.FORMAT") != std::string::npos);
    CHECK(run.err.find("via emulated usb link: read back 0x00000002") != std::string::npos);
    CHECK_FALSE(rig.service->unlocked());

    // A whole register by number.
    const Run whole = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x31"});
    REQUIRE(whole.code == 0);
    CHECK(whole.out == "0x00000031\n");
    CHECK(hwRead(rig, "camrx0", reg.offset) == 0x31);
}

TEST_CASE("diag --usb regs write without unlock is refused by the head; the command unlocks itself", "[diag][usb]")
{
    UsbRig rig;
    auto raw = rig.client->writeRegister("camrx0.PIXEL_FORMAT", 0x12);
    REQUIRE_FALSE(raw);
    CHECK(raw.error().code() == camhead::Errc::refused);
    CHECK(raw.error().message().find("locked") != std::string::npos);
    CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) != 0x12);

    const Run run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x12"});
    REQUIRE(run.code == 0);
    CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) == 0x12);
}

TEST_CASE("diag --usb refusals and usage errors", "[diag][usb]")
{
    UsbRig rig;
    // Read-only register: refused by the head, exit 1, nothing changes.
    const std::uint32_t designId = hwRead(rig, "sysid", 4);
    Run run = usbCmd(rig, {"regs", "write", "sysid.DESIGN_ID", "0"});
    CHECK(run.code == 1);
    CHECK(run.err.find("read-only") != std::string::npos);
    CHECK(run.err.find("not written") != std::string::npos);
    CHECK(hwRead(rig, "sysid", 4) == designId);
    CHECK_FALSE(rig.service->unlocked());

    // A value the field cannot take: the enum names are listed, exit 2, nothing asked.
    run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT.FORMAT", "RAW99"});
    CHECK(run.code == 2);
    CHECK(run.err.find("RAW10") != std::string::npos);
    CHECK(run.asked.empty());
    run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT.FORMAT", "16"});
    CHECK(run.code == 2);
    run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x100000000"});
    CHECK(run.code == 2);

    // Declined at the prompt: nothing is sent.
    const auto controls = rig.link->controlCount();
    run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x5"}, false);
    CHECK(run.code == 1);
    CHECK(run.err.find("not confirmed") != std::string::npos);
    CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) != 0x5);
    CHECK(rig.link->controlCount() == controls + 2); // the INFO exchange only

    for (const auto& args : std::vector<std::vector<std::string>>{
             {}, {"i2c", "detect", "cam"}, {"regs", "list"}, {"fpga"}, {"status", "x"}}) {
        run = usbCmd(rig, args);
        CHECK(run.code == 2);
        CHECK(run.err.find("camhead-diag --usb --help") != std::string::npos);
    }
}

TEST_CASE("diag --usb fpga info: the sysid block over USB against the head's design", "[diag][usb]")
{
    UsbRig rig;
    Run run = usbCmd(rig, {"fpga", "info"});
    INFO(run.err);
    CHECK(run.code == 0);
    CHECK(run.out.find("design id   " + camhead::hex(rig.head->design().id, 8) + " (panohead)") != std::string::npos);
    CHECK(run.out.find("matches") != std::string::npos);
    // A bitstream that is not the one the head's INFO names.
    REQUIRE(rig.head->model("sysid")->hwSet("DESIGN_ID", 0x0bad0bad));
    run = usbCmd(rig, {"fpga", "info"});
    CHECK(run.code == 1);
    CHECK(run.out.find("unknown design") != std::string::npos);
    CHECK(run.out.find("MISMATCH") != std::string::npos);
}

TEST_CASE("diag --usb reports a stall, a timeout and an unplug mid-command cleanly", "[diag][usb]")
{
    // Control transfers per exchange: OUT (the command) then IN (the reply). regs write runs
    // INFO (0, 1), UNLOCK (2, 3), REG_WRITE (4, 5), LOCK (6, 7).
    SECTION("stall")
    {
        UsbRig rig;
        rig.link->arm(EmuTransport::Kind::control, 2, EmuTransport::Fault::stall);
        const Run run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x12"});
        CHECK(run.code == 1);
        CHECK(run.err.find("UNLOCK") != std::string::npos);
        CHECK(run.err.find("stalled") != std::string::npos);
        CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) != 0x12);
    }
    SECTION("timeout")
    {
        UsbRig rig;
        rig.link->arm(EmuTransport::Kind::control, 1, EmuTransport::Fault::timeout, true);
        const Run run = usbCmd(rig, {"status"});
        CHECK(run.code == 1);
        CHECK(run.err.find("INFO") != std::string::npos);
        CHECK(run.out.empty());
    }
    SECTION("unplug after the head took the write: the reply is lost, the head locks")
    {
        UsbRig rig;
        rig.link->arm(EmuTransport::Kind::control, 5, EmuTransport::Fault::unplug, true);
        const Run run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x12"});
        CHECK(run.code == 1);
        CHECK(run.err.find("REG_WRITE") != std::string::npos);
        CHECK(run.err.find("unplugged") != std::string::npos);
        CHECK(run.err.find("warning") == std::string::npos); // no LOCK tried on a gone device
        CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) == 0x12);
        CHECK_FALSE(rig.service->unlocked());
        // Every later command fails the same way.
        const Run after = usbCmd(rig, {"status"});
        CHECK(after.code == 1);
        CHECK(after.err.find("unplugged") != std::string::npos);
    }
    SECTION("unplug before the write")
    {
        UsbRig rig;
        rig.link->arm(EmuTransport::Kind::control, 4, EmuTransport::Fault::unplug);
        const Run run = usbCmd(rig, {"regs", "write", "camrx0.PIXEL_FORMAT", "0x12"});
        CHECK(run.code == 1);
        CHECK(run.err.find("unplugged") != std::string::npos);
        CHECK(hwRead(rig, "camrx0", pixelFormat(rig).offset) != 0x12);
    }
}

TEST_CASE("diag --usb commands against a real head over libusb", "[.][diag][usb][hw]")
{
    const char* match = std::getenv("CAMHEAD_USB_DEVICE");
    if (!match) {
        WARN("CAMHEAD_USB_DEVICE=VID:PID|SERIAL not set; skipped");
        return;
    }
    auto parsed = camhead::usb::DeviceMatch::parse(match);
    REQUIRE(parsed);
    auto link = camhead::usb::LibusbTransport::open(*parsed);
    REQUIRE(link);
    auto command = [&](std::vector<std::string> args) {
        std::ostringstream out, err;
        UsbIo io{out, err, false, [](const std::string&) { return true; }};
        Run run;
        run.code = runUsb(**link, args, io);
        run.out = out.str();
        run.err = err.str();
        return run;
    };
    Run run = command({"status"});
    INFO(run.err);
    CHECK(run.code == 0);
    CHECK(run.out.find("pl_design_id=") != std::string::npos);
    CHECK(command({"fpga", "info"}).code == 0);
    run = command({"regs", "write", "sysid.DESIGN_ID", "0"});
    CHECK(run.code == 1);
    CHECK(run.err.find("read-only") != std::string::npos);
}
