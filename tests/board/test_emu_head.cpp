// The emulated head built from emu-ring8, brought up by the real bring-up code.
#include "camhead/drivers/camrx.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/platform/emu_head.hpp"
#include "camhead/regs/panohead/camrx.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::platform;
using namespace std::chrono_literals;

namespace {

std::unique_ptr<EmuHead> emuRing8()
{
    auto board = board::loadBoard("emu-ring8", std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp");
    REQUIRE(board);
    auto head = EmuHead::create(*board);
    REQUIRE(head);
    return std::move(*head);
}

} // namespace

TEST_CASE("every IP window of the design exists, sysid first", "[emu][head]")
{
    auto head = emuRing8();
    auto sysid = head->window("sysid");
    REQUIRE(sysid);
    CHECK((*sysid)->physBase() == head->design().findInstance("sysid")->base);
    CHECK(head->window("camrx7"));
    CHECK(head->window("camrx8").error().message() ==
          "design panohead has no IP instance \"camrx8\"");
    CHECK(head->irq("stitcher"));
}

TEST_CASE("bring-up identifies the design and all eight sensors", "[emu][head][bringup]")
{
    auto head = emuRing8();
    auto report = pipeline::bringUp(*head);
    REQUIRE(report);
    CHECK(report->identity.designId == head->design().id);
    REQUIRE(report->sensors.size() == 8);
    CHECK(report->sensorsUp() == 8);
    CHECK(report->sensors[3].where == "cam-i2c/cam-mux.ch3@0x10");
    CHECK(*report->sensors[3].chipId == 0x0219);
    // All sensors power up together: one 0.5 ms settle plus one 6.2 ms
    // start-up, then the I2C traffic (mux selects and chip-id reads at 400 kHz).
    CHECK(report->elapsed > 6700us);
    CHECK(report->elapsed < 6700us + 3ms);
}

TEST_CASE("bring-up refuses a bitstream of another design, naming both ids", "[emu][head][bringup]")
{
    auto head = emuRing8();
    REQUIRE(head->ipModel("sysid")->hwSet("DESIGN_ID", 0x12345678));
    auto report = pipeline::bringUp(*head);
    REQUIRE_FALSE(report);
    CHECK(report.error().code() == Errc::mismatch);
    CHECK(report.error().message() ==
          "sysid: the loaded bitstream is design unknown (id 0x12345678), the board expects "
          "panohead (id " + hex(head->design().id, 8) + ")");
}

TEST_CASE("bring-up refuses a window without the camhead magic", "[emu][head][bringup]")
{
    auto head = emuRing8();
    REQUIRE(head->ipModel("sysid")->hwSet("MAGIC", 0xffffffff));
    auto report = pipeline::bringUp(*head);
    REQUIRE_FALSE(report);
    CHECK(report.error().message().find("sysid: no camhead design loaded (magic 0xffffffff") == 0);
}

TEST_CASE("a dead sensor is reported and the others still come up", "[emu][head][fault]")
{
    auto head = emuRing8();
    // Camera 6 has a blown supply: its enable pin has no effect.
    REQUIRE(head->sensorModel(6));
    head->sensorModel(6)->setPowerPin(0);
    REQUIRE(head->gpioSim().listen("emu-gpio", "CAM6_PWR_EN", [&](int) {
        head->sensorModel(6)->setPowerPin(0);
    }));
    auto report = pipeline::bringUp(*head);
    REQUIRE(report);
    CHECK(report->sensorsUp() == 7);
    REQUIRE(report->sensors[6].error);
    CHECK(report->sensors[6].error->code() == Errc::nack);
    CHECK(report->sensors[6].error->message() ==
          "imx219 at 0x10: cam-i2c: address 0x10 (write) not acknowledged");
}

TEST_CASE("bring-up leaves the sensors powered and out of reset", "[emu][head][bringup]")
{
    auto head = emuRing8();
    auto report = pipeline::bringUp(*head);
    REQUIRE(report);
    CHECK(*head->gpioSim().level("emu-gpio", "CAM0_PWR_EN") == 1);
    CHECK(*head->gpioSim().level("emu-gpio", "CAM0_XCLR") == 1);
    CHECK(*head->gpioSim().level("emu-gpio", "I2C_MUX_RESET_N") == 1);
    report->lines.clear();
    CHECK(head->gpioSim().request({"", "CAM0_XCLR", hal::GpioDirection::output, false, 1, "diag"}));
}

TEST_CASE("the receiver driver programs 10-bit clip thresholds and refuses inverted ones",
          "[emu][head][camrx]")
{
    namespace camrx = regs::panohead::camrx;
    auto head = emuRing8();
    auto window = head->window("camrx0");
    REQUIRE(window);
    drivers::CamrxDriver driver(**window);
    drivers::CamrxConfig config;
    config.width = 64;
    config.height = 32;
    std::vector<std::unique_ptr<hal::DmaBuffer>> ring;
    for (std::size_t i = 0; i < 3; ++i) {
        auto buffer = head->dma().allocate(drivers::CamrxDriver::minimumStride(64, true) * 32, "ring");
        REQUIRE(buffer);
        config.ring[i] = buffer->get();
        ring.push_back(std::move(*buffer));
    }
    REQUIRE(driver.configure(config));
    auto thresholds = (*window)->read32(camrx::STAT_CLIP_THRESH::offset);
    REQUIRE(thresholds);
    // The register's reset (16/4080) would never count a saturated 10-bit pixel.
    CHECK(camrx::STAT_CLIP_THRESH::LOW::get(*thresholds) == 80);
    CHECK(camrx::STAT_CLIP_THRESH::HIGH::get(*thresholds) == 1015);

    config.clipLow = 1015;
    auto refused = driver.configure(config);
    REQUIRE_FALSE(refused);
    CHECK(refused.error().message() ==
          "camrx0: clip thresholds: LOW 1015 must be below HIGH 1015, at most 1023 (10-bit codes)");
}
