// Kernel-driven cameras: the V4L2 backend against an emulated video node and
// sensor sub-device with the kernel's semantics, exposure mapping and
// attribution, faults, and backend selection from board files.
#include "camhead/capture/emu_v4l2.hpp"
#include "camhead/capture/libcamera_source.hpp"
#include "camhead/capture/open_source.hpp"
#include "camhead/capture/v4l2_source.hpp"

#include <catch2/catch.hpp>
#include <linux/videodev2.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

using namespace camhead;
using namespace camhead::capture;
using namespace std::chrono_literals;

namespace {

EmuCameraSpec imx219Spec()
{
    EmuCameraSpec spec;
    spec.controls = *SensorControlModel::forPart("imx219");
    return spec;
}

StreamRequest vga() { return {640, 480, PixelFormat::srggb10, 4}; }

std::uint16_t firstPixel(const Frame& frame)
{
    REQUIRE(frame.pixels.size() >= 2);
    return std::uint16_t(frame.pixels[0] | (frame.pixels[1] << 8));
}

V4l2SourceConfig imx219Config() { return {"/dev/video0", "/dev/v4l-subdev0", *SensorControlModel::forPart("imx219")}; }

} // namespace

TEST_CASE("V4L2 source: the driver's adjusted format, buffers and control limits", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    V4l2Source source(emu, imx219Config());
    auto format = source.configure({600, 500, PixelFormat::srggb10, 12});
    REQUIRE(format);
    CHECK(format->width == 640); // the nearest mode the driver offers
    CHECK(format->height == 480);
    CHECK(format->stride == 1280);
    CHECK(format->frameBytes == 1280u * 480u);
    CHECK(format->buffers == 8); // REQBUFS clamps the count
    CHECK(emu.mappedBuffers() == 8);
    // Line time (width + HBLANK) / PIXEL_RATE.
    CHECK(source.lineTimeUs() == Approx((640.0 + 1808.0) / 182.4));
    CHECK(source.limits().minExposureUs == Approx(4 * source.lineTimeUs()));
    CHECK(source.limits().maxExposureUs == Approx(1759 * source.lineTimeUs()));
    CHECK(source.limits().minGain == Approx(1.0));
    CHECK(source.limits().maxGain == Approx(256.0 / 24.0)); // code 232
}

TEST_CASE("V4L2 source: exposure clamps to the part and rounds to lines and gain codes", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    V4l2Source source(emu, imx219Config());
    REQUIRE(source.configure(vga()));
    const double line = source.lineTimeUs();
    auto applied = source.setExposure({1e9, 100});
    REQUIRE(applied);
    CHECK(applied->exposureUs == Approx(1759 * line));
    CHECK(applied->analogueGain == Approx(256.0 / 24.0));
    applied = source.setExposure({1, 0.25});
    REQUIRE(applied);
    CHECK(applied->exposureUs == Approx(4 * line));
    CHECK(applied->analogueGain == Approx(1.0));
    applied = source.setExposure({100.4 * line, 2.0});
    REQUIRE(applied);
    CHECK(applied->exposureUs == Approx(100 * line));
    CHECK(applied->analogueGain == Approx(2.0)); // code 128
    CHECK_FALSE(source.setExposure({-1, 1}));
    CHECK_FALSE(source.setExposure({100, std::nan("")}));
}

TEST_CASE("V4L2 source: frames carry the exposure they were taken with, through the sensor's delays", "[capture][v4l2]")
{
    for (bool multiplanar : {false, true}) {
        INFO("multiplanar " << multiplanar);
        auto spec = imx219Spec();
        spec.multiplanar = multiplanar;
        EmuV4l2 emu(spec);
        V4l2Source source(emu, imx219Config());
        REQUIRE(source.configure(vga()));
        const double line = source.lineTimeUs();
        REQUIRE(source.setExposure({400 * line, 1.0}));
        REQUIRE(source.start());
        std::vector<Frame> frames;
        for (int i = 0; i < 12; ++i) {
            auto frame = source.waitFrame(1s);
            REQUIRE(frame);
            CHECK(frame->sequence == std::uint64_t(i));
            CHECK(frame->dmabufFd >= 0);
            // The reported exposure is what the pixels show.
            CHECK(firstPixel(*frame) == EmuV4l2::levelOf(frame->exposure.exposureUs / line, frame->exposure.analogueGain));
            frames.push_back(*frame);
            if (i == 3)
                REQUIRE(source.setExposure({800 * line, 2.0}));
            if (i == 6)
                REQUIRE(source.setExposure({200 * line, 1.0}));
            REQUIRE(source.release(*frame));
        }
        // Written after frame 3: gain (delay 1) from frame 5, exposure (delay 2) from frame 6.
        CHECK(frames[4].exposure.analogueGain == Approx(1.0));
        CHECK(frames[5].exposure.analogueGain == Approx(2.0));
        CHECK(frames[5].exposure.exposureUs == Approx(400 * line));
        CHECK(frames[6].exposure.exposureUs == Approx(800 * line));
        CHECK(frames[9].exposure.exposureUs == Approx(200 * line));
        CHECK(frames[11].exposure.exposureUs == Approx(200 * line));
        // struct timeval: microseconds.
        CHECK(std::abs((frames[1].timestamp - frames[0].timestamp - hal::Nanos(33'333'333)).count()) < 1000);
        REQUIRE(source.stop());
    }
}

TEST_CASE("V4L2 source: frames not released are dropped by the driver and show as sequence gaps", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    V4l2Source source(emu, imx219Config());
    auto format = source.configure({640, 480, PixelFormat::srggb10, 2});
    REQUIRE(format);
    REQUIRE(format->buffers == 2);
    REQUIRE(source.start());
    auto a = source.waitFrame(1s);
    auto b = source.waitFrame(1s);
    REQUIRE(a);
    REQUIRE(b);
    // Both buffers are with us: the sensor runs on and its frames are lost.
    auto none = source.waitFrame(100ms);
    REQUIRE_FALSE(none);
    CHECK(none.error().code() == Errc::timeout);
    REQUIRE(source.release(*a));
    CHECK_FALSE(source.release(*a)); // twice
    auto c = source.waitFrame(1s);
    REQUIRE(c);
    CHECK(c->sequence > b->sequence + 1);
    CHECK(emu.framesDropped() >= 1);
}

TEST_CASE("V4L2 source: a corrupted frame is recycled and the next one delivered", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    emu.corruptFrame(1);
    V4l2Source source(emu, imx219Config());
    REQUIRE(source.configure(vga()));
    REQUIRE(source.start());
    auto f0 = source.waitFrame(1s);
    REQUIRE(f0);
    REQUIRE(source.release(*f0));
    auto f2 = source.waitFrame(1s);
    REQUIRE(f2);
    CHECK(f2->sequence == 2);
}

TEST_CASE("V4L2 source: an unplugged camera is reported, not waited for", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    V4l2Source source(emu, imx219Config());
    REQUIRE(source.configure(vga()));
    REQUIRE(source.start());
    REQUIRE(source.waitFrame(1s));
    emu.unplug();
    auto frame = source.waitFrame(1s);
    REQUIRE_FALSE(frame);
    CHECK(frame.error().code() == Errc::device_gone);
    CHECK_THAT(frame.error().message(), Catch::Contains("/dev/video0"));
}

TEST_CASE("V4L2 source: refusals name the node and the problem", "[capture][v4l2]")
{
    SECTION("a format the driver does not deliver")
    {
        EmuV4l2 emu(imx219Spec());
        V4l2Source source(emu, imx219Config());
        auto format = source.configure({640, 480, PixelFormat::nv12, 4});
        REQUIRE_FALSE(format);
        CHECK_THAT(format.error().message(), Catch::Contains("does not deliver NV12"));
    }
    SECTION("a missing sub-device")
    {
        EmuV4l2 emu(imx219Spec());
        auto config = imx219Config();
        config.subdev = "/dev/v4l-subdev7";
        V4l2Source source(emu, config);
        auto format = source.configure(vga());
        REQUIRE_FALSE(format);
        CHECK(format.error().code() == Errc::not_found);
        CHECK_THAT(format.error().message(), Catch::Contains("/dev/v4l-subdev7"));
    }
    SECTION("no dmabuf export: frames carry no fd")
    {
        auto spec = imx219Spec();
        spec.exportDmabuf = false;
        EmuV4l2 emu(spec);
        V4l2Source source(emu, imx219Config());
        REQUIRE(source.configure(vga()));
        REQUIRE(source.start());
        auto frame = source.waitFrame(1s);
        REQUIRE(frame);
        CHECK(frame->dmabufFd == -1);
    }
    SECTION("start before configure, wait before start")
    {
        EmuV4l2 emu(imx219Spec());
        V4l2Source source(emu, imx219Config());
        CHECK_FALSE(source.start());
        CHECK_FALSE(source.waitFrame(10ms));
        CHECK_FALSE(source.setExposure({1000, 1}));
    }
    SECTION("bad requests")
    {
        EmuV4l2 emu(imx219Spec());
        V4l2Source source(emu, imx219Config());
        CHECK_FALSE(source.configure({0, 480, PixelFormat::srggb10, 4}));
        CHECK_FALSE(source.configure({640, 480, PixelFormat::srggb10, 0}));
    }
}

TEST_CASE("V4L2 source: every fd and mapping is given back", "[capture][v4l2]")
{
    EmuV4l2 emu(imx219Spec());
    {
        V4l2Source source(emu, imx219Config());
        REQUIRE(source.configure(vga()));
        REQUIRE(source.start());
        REQUIRE(source.waitFrame(1s));
    }
    CHECK(emu.openHandles() == 0);
    CHECK(emu.mappedBuffers() == 0);
}

TEST_CASE("sensor control models: IMX219 gain codes, linear parts, unknown parts", "[capture]")
{
    auto imx219 = SensorControlModel::forPart("imx219");
    REQUIRE(imx219);
    CHECK(imx219->gainOfCode(0) == Approx(1.0));
    CHECK(imx219->gainOfCode(128) == Approx(2.0));
    CHECK(imx219->codeOfGain(4.0) == Approx(192.0));
    auto linear = SensorControlModel::forPart("linear:16");
    REQUIRE(linear);
    CHECK(linear->gainOfCode(32) == Approx(2.0));
    CHECK_FALSE(SensorControlModel::forPart("linear:0"));
    CHECK_FALSE(SensorControlModel::forPart("linear:x"));
    auto unknown = SensorControlModel::forPart("ov9281");
    REQUIRE_FALSE(unknown);
    CHECK_THAT(unknown.error().message(), Catch::Contains("ov9281"));
}

TEST_CASE("DelayedValue: a frame gets the value in effect at its sequence", "[capture]")
{
    DelayedValue value(1);
    value.set(2, 5);
    value.set(3, 8);
    CHECK(value.at(4) == 1);
    CHECK(value.at(5) == 2);
    CHECK(value.at(9) == 3);
    value.set(4, 7); // overtakes the write for frame 8
    CHECK(value.at(8) == 4);
    value.prune(7);
    CHECK(value.at(7) == 4);
}

namespace {

// emu-ring8's board with slot 0 taken from the kernel as `capture` says.
Result<board::Board> boardWithCapture(const nlohmann::json& capture)
{
    const auto path = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "emu-ring8" / "board.json";
    std::ifstream in(path);
    auto doc = nlohmann::json::parse(in);
    doc["sensors"][0]["capture"] = capture;
    return board::parseBoard(doc.dump(), path);
}

} // namespace

TEST_CASE("capture backend selection from the board file", "[capture][board]")
{
    EmuV4l2 emu(imx219Spec());
    SECTION("v4l2")
    {
        auto board = boardWithCapture({{"backend", "v4l2"}, {"video", "/dev/video0"}, {"subdev", "/dev/v4l-subdev0"}});
        REQUIRE(board);
        const auto& slot = board->sensors[0];
        CHECK(slot.capture.backend == board::CaptureDesc::Backend::v4l2);
        auto source = openSource(slot, emu);
        REQUIRE(source);
        CHECK((*source)->describe() == "v4l2 /dev/video0 + /dev/v4l-subdev0");
        REQUIRE((*source)->configure(vga()));
        REQUIRE((*source)->start());
        CHECK((*source)->waitFrame(1s));
        // The other slots stay with the PL.
        CHECK(board->sensors[1].capture.backend == board::CaptureDesc::Backend::fpga);
        auto fpga = openSource(board->sensors[1], emu);
        REQUIRE_FALSE(fpga);
        CHECK_THAT(fpga.error().message(), Catch::Contains("received by the PL"));
    }
    SECTION("libcamera")
    {
        auto board = boardWithCapture({{"backend", "libcamera"}, {"camera", "/base/soc/i2c0mux/i2c@1/imx219@10"}});
        REQUIRE(board);
        auto source = openSource(board->sensors[0], emu);
        if (libcameraAvailable()) {
            REQUIRE(source);
            CHECK((*source)->describe() == "libcamera /base/soc/i2c0mux/i2c@1/imx219@10");
        } else {
            REQUIRE_FALSE(source);
            CHECK(source.error().code() == Errc::unsupported);
        }
    }
    SECTION("errors name the board path")
    {
        auto unknown = boardWithCapture({{"backend", "mipi"}});
        REQUIRE_FALSE(unknown);
        CHECK_THAT(unknown.error().message(), Catch::Contains("$.sensors[0].capture.backend"));
        CHECK_THAT(unknown.error().message(), Catch::Contains("fpga, libcamera, v4l2"));
        auto noVideo = boardWithCapture({{"backend", "v4l2"}});
        REQUIRE_FALSE(noVideo);
        CHECK_THAT(noVideo.error().message(), Catch::Contains("$.sensors[0].capture.video"));
        auto notObject = boardWithCapture("v4l2");
        REQUIRE_FALSE(notObject);
        CHECK_THAT(notObject.error().message(), Catch::Contains("$.sensors[0].capture"));
        auto badModel = boardWithCapture({{"backend", "v4l2"}, {"video", "/dev/video0"}, {"controls", "linear:-1"}});
        REQUIRE(badModel);
        CHECK_FALSE(openSource(badModel->sensors[0], emu));
    }
}

TEST_CASE("a real V4L2 camera streams through the Linux backend", "[.][hw][capture]")
{
    auto io = makeLinuxV4l2Io();
    V4l2Source source(*io, imx219Config());
    REQUIRE(source.configure({1640, 1232, PixelFormat::srggb10, 4}));
    REQUIRE(source.start());
    for (int i = 0; i < 10; ++i) {
        auto frame = source.waitFrame(1s);
        REQUIRE(frame);
        REQUIRE(source.release(*frame));
    }
}

TEST_CASE("a real libcamera camera streams with manual exposure", "[.][hw][capture]")
{
    const char* id = std::getenv("CAMHEAD_LIBCAMERA_ID");
    REQUIRE(id);
    auto source = makeLibcameraSource(id);
    REQUIRE(source);
    REQUIRE(source->configure({1640, 1232, PixelFormat::srggb10, 4}));
    REQUIRE(source->setExposure({10'000, 2.0}));
    REQUIRE(source->start());
    for (int i = 0; i < 10; ++i) {
        auto frame = source->waitFrame(1s);
        REQUIRE(frame);
        REQUIRE(source->release(*frame));
    }
}
