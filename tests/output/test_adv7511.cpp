// ADV7511 driver against its model: power-up sequence, EDID over DDC, CSC, hot-plug.
#include "camhead/drivers/adv7511.hpp"
#include "camhead/hal/emu/adv7511_model.hpp"
#include "camhead/output/edid.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;

namespace {

const std::filesystem::path edidDir = std::filesystem::path(CAMHEAD_DATA_DIR) / "edid";

std::vector<std::uint8_t> edidBytes(const char* name)
{
    return VirtualMonitor::fromFile(edidDir / name).value().edid();
}

struct Bench {
    VirtualClock clock;
    EmuI2cBus bus{"hdmi-i2c", 100'000, clock};
    std::shared_ptr<VirtualMonitor> monitor;
    std::shared_ptr<Adv7511Model> chip;
    drivers::Adv7511 driver;

    explicit Bench(const char* edidFile)
        : monitor(std::make_shared<VirtualMonitor>(edidBytes(edidFile))),
          chip(std::make_shared<Adv7511Model>("hdmi", bus.root(), monitor)),
          driver(drivers::Adv7511Wiring{&bus, 0x39, 0x3f, nullptr, 0, nullptr}, clock)
    {
        REQUIRE(bus.root().attach(0x39, chip));
    }
};

} // namespace

TEST_CASE("the ADV7511 identifies itself and powers up into a sending state", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    CHECK(bench.driver.identify().value() == 0x7511);
    CHECK(bench.chip->outputProblem() == "powered down (0x41[6] set)");
    REQUIRE(bench.driver.powerUp());
    REQUIRE(bench.driver.configureVideo({}));
    CHECK(bench.chip->outputProblem().empty());
    CHECK(bench.chip->reg(0x43) == 0x7e);
    CHECK(bench.chip->reg(0xaf) & 0x02);
    auto sense = bench.driver.sense().value();
    CHECK(sense.hotPlug);
    CHECK(sense.monitorSense);
}

TEST_CASE("skipping the fixed register writes leaves the model naming the register", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    REQUIRE(bench.bus.writeReg8(0x39, 0x41, 0x10)); // power up only
    REQUIRE(bench.bus.writeReg8(0x39, 0x16, 0x30));
    CHECK(bench.chip->outputProblem().find("fixed register 0x98") != std::string::npos);
}

TEST_CASE("the EDID read over DDC at a programmed map address is the monitor's", "[adv7511]")
{
    Bench bench("dell-p2415q-hdmi2.0.bin");
    drivers::Adv7511 driver(drivers::Adv7511Wiring{&bench.bus, 0x39, 0x33}, bench.clock);
    REQUIRE(driver.powerUp());
    CHECK(bench.chip->reg(0x43) == 0x66);
    auto edid = driver.readEdid();
    REQUIRE(edid);
    CHECK(*edid == edidBytes("dell-p2415q-hdmi2.0.bin"));
    auto parsed = output::parseEdid(*edid);
    REQUIRE(parsed);
    CHECK(parsed->monitorName == "DELL P2415Q");
}

TEST_CASE("a three-block EDID is read as two DDC segments", "[adv7511]")
{
    Bench bench("acer-xv273k-dp.bin");
    REQUIRE(bench.driver.powerUp());
    auto edid = bench.driver.readEdid();
    REQUIRE(edid);
    CHECK(edid->size() == 384);
    CHECK(*edid == edidBytes("acer-xv273k-dp.bin"));
}

TEST_CASE("power-up without a monitor is refused and HPD is reported low", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    bench.monitor->unplug();
    CHECK_FALSE(bench.driver.sense().value().hotPlug);
    auto up = bench.driver.powerUp();
    REQUIRE_FALSE(up);
    CHECK(up.error().code() == Errc::refused);
    CHECK(up.error().message().find("HPD low") != std::string::npos);
}

TEST_CASE("YCbCr 4:2:2 input gets a BT.709 CSC that maps white, black and red", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    REQUIRE(bench.driver.powerUp());
    drivers::Adv7511Video video;
    video.input = drivers::Adv7511Video::Input::ycbcr422;
    REQUIRE(bench.driver.configureVideo(video));
    CHECK(bench.chip->outputProblem().empty());
    auto to8 = [](std::array<int, 3> rgb12) {
        return std::array<int, 3>{(rgb12[0] + 8) / 16, (rgb12[1] + 8) / 16, (rgb12[2] + 8) / 16};
    };
    auto rgb = [&](int y, int cb, int cr) {
        return to8(bench.chip->convert({cr * 16, y * 16, cb * 16}));
    };
    auto near = [](std::array<int, 3> a, std::array<int, 3> b) {
        for (std::size_t i = 0; i < 3; ++i)
            if (std::abs(a[i] - b[i]) > 1)
                return false;
        return true;
    };
    CHECK(near(rgb(235, 128, 128), {255, 255, 255}));
    CHECK(near(rgb(16, 128, 128), {0, 0, 0}));
    CHECK(near(rgb(63, 102, 240), {255, 0, 0})); // BT.709 limited-range red
    // Same coefficients as ADI's table (Linux adv7511_csc_ycbcr_to_rgb) within 1%.
    const std::uint16_t adi[12] = {0x0734, 0x04ad, 0x0000, 0x1c1b, 0x1ddc, 0x04ad,
                                   0x1f24, 0x0135, 0x0000, 0x04ad, 0x087c, 0x1b77};
    const auto ours = drivers::Adv7511::ycbcr709ToRgbCoefficients();
    for (std::size_t i = 0; i < 12; ++i) {
        auto signedValue = [](std::uint16_t v) { return v >= 4096 ? int(v) - 8192 : int(v); };
        INFO("coefficient " << i);
        CHECK(std::abs(signedValue(ours[i]) - signedValue(adi[i])) <=
              std::max(2, std::abs(signedValue(adi[i])) / 100));
    }
}

TEST_CASE("unplug at a frame resets the chip; replug needs a new power-up and EDID", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    REQUIRE(bench.driver.powerUp());
    REQUIRE(bench.driver.configureVideo({}));
    CHECK(bench.driver.takeHotPlugEvent().value() == false);
    bench.monitor->scheduleUnplug(3);
    bench.monitor->schedulePlug(5, edidBytes("dell-p2415q-hdmi2.0.bin"));
    bench.monitor->frameTick();
    bench.monitor->frameTick();
    CHECK(bench.chip->sendingVideo());
    bench.monitor->frameTick(); // frame 3: unplugged
    CHECK(bench.chip->outputProblem() == "no monitor: HPD is low");
    CHECK(bench.driver.takeHotPlugEvent().value());
    CHECK_FALSE(bench.driver.sense().value().hotPlug);
    bench.monitor->frameTick();
    bench.monitor->frameTick(); // frame 5: another monitor
    CHECK(bench.driver.takeHotPlugEvent().value());
    CHECK(bench.driver.sense().value().hotPlug);
    CHECK(bench.chip->outputProblem() == "powered down (0x41[6] set)");
    REQUIRE(bench.driver.powerUp());
    REQUIRE(bench.driver.configureVideo({}));
    CHECK(bench.chip->sendingVideo());
    auto edid = bench.driver.readEdid();
    REQUIRE(edid);
    CHECK(output::parseEdid(*edid).value().monitorName == "DELL P2415Q");
}

TEST_CASE("an EDID read times out with a clear message when DDC never finishes", "[adv7511]")
{
    Bench bench("dell-2408wfp-dp.bin");
    REQUIRE(bench.driver.powerUp());
    bench.monitor->unplug(); // HPD drops: the chip stops answering on the EDID map
    auto edid = bench.driver.readEdid();
    REQUIRE_FALSE(edid);
    CHECK(edid.error().code() == Errc::timeout);
    CHECK(edid.error().message().find("200 ms") != std::string::npos);
}
