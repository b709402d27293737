// IMX219 physics side and the receiver: frames from the scene into DDR with statistics.
#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/camrx_model.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"
#include "camhead/hal/emu/imx219_model.hpp"
#include "camhead/regs/panohead/camrx.hpp"
#include "camhead/regs/regmap.hpp"

#include "tiny_optics.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace camhead;
using namespace camhead::hal::emu;
namespace imx219 = camhead::chips::imx219;
namespace camrx = camhead::regs::panohead::camrx;

namespace {

using test::TinyPinhole;
using test::uniformScene;


struct Rig {
    VirtualClock clock;
    Imx219Model sensor{"cam0", clock};

    Rig()
    {
        sensor.setPowerPin(1);
        sensor.setXclrPin(1);
        clock.advance(Imx219Model::xclrDelay);
        sensor.setOptics(std::make_shared<TinyPinhole>());
        SensorPhysics physics;
        physics.noise = false;
        sensor.setPhysics(physics);
    }
    void write16(std::uint16_t reg, std::uint16_t value)
    {
        std::uint8_t bytes[4] = {std::uint8_t(reg >> 8), std::uint8_t(reg), std::uint8_t(value >> 8),
                                 std::uint8_t(value)};
        REQUIRE(sensor.i2cWrite(bytes));
    }
    void write8(std::uint16_t reg, std::uint8_t value)
    {
        std::uint8_t bytes[3] = {std::uint8_t(reg >> 8), std::uint8_t(reg), value};
        REQUIRE(sensor.i2cWrite(bytes));
    }
    // The tiny mode plus streaming, 10 ms exposure at unity gain.
    void configure()
    {
        write16(imx219::X_OUTPUT_SIZE::address, 64);
        write16(imx219::Y_OUTPUT_SIZE::address, 48);
        write8(imx219::BINNING_MODE_H::address, 1);
        write8(imx219::BINNING_MODE_V::address, 1);
        // 10 ms = lines * 3448 / 182.4 MHz -> 529 lines
        write16(imx219::COARSE_INTEGRATION_TIME::address, 529);
        write8(imx219::MODE_SELECT::address, 1);
    }
};

} // namespace

TEST_CASE("a sensor in standby refuses to produce a frame", "[emu][sensor]")
{
    Rig rig;
    auto frame = rig.sensor.captureFrame();
    REQUIRE_FALSE(frame);
    CHECK(frame.error().code() == Errc::refused);
    CHECK(frame.error().message() == "imx219(cam0): frame requested in standby (MODE_SELECT is 0)");
}

TEST_CASE("a mode the calibration does not describe is refused", "[emu][sensor]")
{
    Rig rig;
    rig.write8(imx219::MODE_SELECT::address, 1); // streaming, but still the full-size default
    auto frame = rig.sensor.captureFrame();
    REQUIRE_FALSE(frame);
    CHECK(frame.error().message() ==
          "imx219(cam0): output 3280x2464 is not the calibrated 64x48 mode");
}

TEST_CASE("a sensor held in reset refuses to produce a frame", "[emu][sensor]")
{
    Rig rig;
    rig.configure();
    rig.sensor.setXclrPin(0);
    auto frame = rig.sensor.captureFrame();
    REQUIRE_FALSE(frame);
    CHECK(frame.error().message() == "imx219(cam0): frame requested while held in reset or starting");
}

TEST_CASE("exposure, analog and digital gain follow the IMX219 formulas", "[emu][sensor]")
{
    Rig rig;
    rig.configure();
    CHECK(rig.sensor.exposureUs() == Approx(529 * 3448 / 182.4));
    rig.write8(imx219::ANALOG_GAIN::address, 128);
    CHECK(rig.sensor.analogGain() == Approx(2.0));
    rig.write16(imx219::DIGITAL_GAIN::address, 0x0180);
    CHECK(rig.sensor.digitalGain() == Approx(1.5));
    rig.write16(imx219::FRAME_LENGTH_LINES::address, 1763);
    CHECK(rig.sensor.frameTime().count() == Approx(1763 * 3448 / 182.4e6 * 1e9).epsilon(1e-6));
}

TEST_CASE("the reference exposure maps scene value to the same fraction of white", "[emu][sensor]")
{
    Rig rig;
    rig.configure();
    rig.sensor.setScene(uniformScene(0.5f));
    auto frame = rig.sensor.captureFrame();
    REQUIRE(frame);
    // black 64 + 0.5 * (1023 - 64) * (exposure / 10 ms)
    const double expected = 64 + 0.5 * 959 * (529 * 3448 / 182.4) / 10'000;
    CHECK(frame->pixels[100] == std::lround(expected));
    rig.write8(imx219::ANALOG_GAIN::address, 232); // 10.67x: saturates
    frame = rig.sensor.captureFrame();
    REQUIRE(frame);
    CHECK(frame->pixels[100] == 1023);
}

TEST_CASE("noise is seeded: the same seed gives the same frame", "[emu][sensor]")
{
    auto render = [](std::uint64_t seed) {
        Rig rig;
        rig.configure();
        rig.sensor.setScene(uniformScene(0.3f));
        SensorPhysics physics;
        physics.seed = seed;
        rig.sensor.setPhysics(physics);
        return rig.sensor.captureFrame()->pixels;
    };
    CHECK(render(7) == render(7));
    CHECK(render(7) != render(8));
}

TEST_CASE("a seeded noisy frame is pinned: rows render in parallel from the same noise stream",
          "[emu][sensor]")
{
    // The renderer splits rows across cores, each starting the serial xorshift stream at
    // its row (a jump of y x width draws); these CRCs are the serial renderer's frames.
    TinyPinhole optics;
    const auto scene = uniformScene(0.3f);
    SensorRenderer renderer;
    renderer.prepare(optics, scene.get(), true);
    SensorPhysics physics;
    physics.seed = 7;
    std::vector<std::uint16_t> pixels(std::size_t(optics.width()) * std::size_t(optics.height()));
    const SensorRenderer::RowExposure exposure = [](int row) { return row & 2 ? 0.5 : 1.0; };
    auto crc = [&pixels] {
        return camhead::crc32({reinterpret_cast<const std::uint8_t*>(pixels.data()), pixels.size() * 2});
    };
    // Pinned on x86-64 only: elsewhere the compiler may fuse the ADC's multiply-add.
    std::vector<std::uint32_t> crcs;
    renderer.render(physics, 3, exposure, 1.5, nullptr, pixels);
    crcs.push_back(crc());
    const SensorRenderer::Pattern ramp = [](int x, int y) { return (x + 2 * y) / 160.0; };
    renderer.render(physics, 4, exposure, 1.0, &ramp, pixels);
    crcs.push_back(crc());
    physics.responseExponent = 0.8;
    renderer.render(physics, 5, exposure, 1.0, nullptr, pixels);
    crcs.push_back(crc());
    CHECK(crcs[0] != crcs[1]);
#if defined(__x86_64__)
    CHECK(crcs == std::vector<std::uint32_t>{0x84a3f8c7u, 0xce4a5b59u, 0x0540f14eu});
#endif
}

TEST_CASE("out-of-range gain codes are refused by the model", "[emu][sensor]")
{
    Rig rig;
    rig.configure();
    rig.write8(imx219::ANALOG_GAIN::address, 240);
    CHECK(rig.sensor.captureFrame().error().message() ==
          "imx219(cam0): ANALOG_GAIN code 240 is above the part's 232");
}

namespace {

const regs::IpCore& camrxCore()
{
    return *regs::findDesign("panohead")->findIpCore("camrx");
}

void programReceiver(CamrxModel& rx, std::uint64_t base, std::uint32_t stride)
{
    REQUIRE(rx.mmioWrite(camrx::GEOMETRY::offset,
                         camrx::GEOMETRY::WIDTH::make(64) | camrx::GEOMETRY::HEIGHT::make(48)));
    REQUIRE(rx.mmioWrite(camrx::PIXEL_FORMAT::offset,
                         camrx::PIXEL_FORMAT::FORMAT::make(camrx::PIXEL_FORMAT::FORMAT::RAW10)));
    for (std::uint32_t i = 0; i < 3; ++i)
        REQUIRE(rx.mmioWrite(camrx::RING_ADDR::offset(i), std::uint32_t(base + i * stride * 48)));
    REQUIRE(rx.mmioWrite(camrx::RING_STRIDE::offset, stride));
    REQUIRE(rx.mmioWrite(camrx::CTRL::offset,
                         camrx::CTRL::ENABLE::make(1) | camrx::CTRL::STATS_ENABLE::make(1)));
}

} // namespace

TEST_CASE("the receiver writes demosaiced frames round the ring with statistics", "[emu][camrx]")
{
    Rig rig;
    rig.configure();
    rig.sensor.setScene(uniformScene(0.25f));
    EmuMemory memory(0x1000'0000, 1 << 20);
    CamrxModel rx("camrx0", camrxCore(), memory);
    programReceiver(rx, 0x1000'0000, 384);
    for (int i = 0; i < 4; ++i) {
        auto frame = rig.sensor.captureFrame();
        REQUIRE(frame);
        REQUIRE(rx.receive(*frame));
    }
    CHECK(*rx.peek("FRAME_COUNT") == 4);
    CHECK(camrx::RING_INDEX::LAST::get(*rx.peek("RING_INDEX")) == 0); // slots 0,1,2,0
    auto pixel = memory.map(0x1000'0000 + 10 * 384 + 10 * 6, 6);
    REQUIRE(pixel);
    const int red = (*pixel)[0] | (*pixel)[1] << 8;
    const int expected = int(std::lround(64 + 0.25 * 959 * (529 * 3448 / 182.4) / 10'000));
    CHECK(red == expected);
    // Uniform scene: every pixel in one histogram bin, the mean is that value.
    CHECK(*rx.peek("HIST" + std::to_string(expected >> 4)) == 64u * 48u);
    CHECK(*rx.peek("STAT_MEAN") == std::uint32_t(expected * 16));
    CHECK(*rx.peek("STAT_FRAME") == 4);
}

TEST_CASE("a geometry mismatch drops the frame and flags SYNC_LOST", "[emu][camrx]")
{
    Rig rig;
    rig.configure();
    rig.sensor.setScene(uniformScene(0.25f));
    EmuMemory memory(0x1000'0000, 1 << 20);
    CamrxModel rx("camrx0", camrxCore(), memory);
    programReceiver(rx, 0x1000'0000, 384);
    REQUIRE(rx.mmioWrite(camrx::GEOMETRY::offset,
                         camrx::GEOMETRY::WIDTH::make(32) | camrx::GEOMETRY::HEIGHT::make(48)));
    auto status = rx.receive(*rig.sensor.captureFrame());
    REQUIRE_FALSE(status);
    CHECK(camrx::ERR_FLAGS::SYNC_LOST::get(*rx.peek("ERR_FLAGS")) == 1);
    CHECK(*rx.peek("FRAME_COUNT") == 0);
    CHECK(rx.framesDropped() == 1);
}

TEST_CASE("a ring slot too small for the frame flags OVERFLOW", "[emu][camrx]")
{
    Rig rig;
    rig.configure();
    EmuMemory memory(0x1000'0000, 1 << 20);
    CamrxModel rx("camrx0", camrxCore(), memory);
    programReceiver(rx, 0x1000'0000, 320); // 64 px * 6 bytes needs 384
    auto status = rx.receive(*rig.sensor.captureFrame());
    REQUIRE_FALSE(status);
    CHECK(camrx::ERR_FLAGS::OVERFLOW::get(*rx.peek("ERR_FLAGS")) == 1);
}

TEST_CASE("the scene is sampled in the project's equirectangular convention", "[emu][scene]")
{
    // Centre column looks along +x, the left quarter along +y, the top row up.
    double u = 0, v = 0;
    RadianceMap::directionToMap({1, 0, 0}, 400, 200, u, v);
    CHECK(u == Approx(200));
    CHECK(v == Approx(100));
    RadianceMap::directionToMap({0, 1, 0}, 400, 200, u, v);
    CHECK(u == Approx(100));
    const auto up = RadianceMap::mapToDirection(200, 0.0, 400, 200);
    CHECK(up.z == Approx(1.0));
    std::vector<float> rgb(4 * 2 * 3, 0.0f);
    rgb[(0 * 4 + 1) * 3] = 1.0f; // texel (1, 0) red
    RadianceMap map(4, 2, rgb);
    CHECK(map.sample(RadianceMap::mapToDirection(1.5, 0.5, 4, 2)).r == Approx(1.0f));
    CHECK(map.sample(RadianceMap::mapToDirection(2.0, 0.5, 4, 2)).r == Approx(0.5f));
}
