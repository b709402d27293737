// The HDMI chain on emulated hardware: EDID-driven mode, timings seen by the capture sink, letterbox, hot-plug.
#include "camhead/hal/emu/capture_sink.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/output/hdmi_output.hpp"
#include "camhead/regs/regmap.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::hal::emu;
using namespace camhead::output;

namespace {

const std::filesystem::path edidDir = std::filesystem::path(CAMHEAD_DATA_DIR) / "edid";

std::vector<std::uint8_t> edidBytes(const char* name)
{
    return VirtualMonitor::fromFile(edidDir / name).value().edid();
}

const regs::IpCore& core(const char* name)
{
    return *regs::findDesign("panohead")->findIpCore(name);
}

WireTiming wire(const VideoTiming& t)
{
    auto v = toVtcTiming(t);
    return {v.hActive, v.hFrontPorch, v.hSync, v.hBackPorch, v.vActive, v.vFrontPorch,
            v.vSync,   v.vBackPorch,  v.pixelClockKhz, v.hsyncPositive, v.vsyncPositive};
}

// A 2:1 test panorama: left half red, right half blue, a green row band.
image::Image8 testPanorama(int width, int height)
{
    image::Image8 img{width, height, 3, std::vector<std::uint8_t>(std::size_t(width) * height * 3)};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            auto* p = &img.samples[(std::size_t(y) * width + x) * 3];
            p[0] = x < width / 2 ? 200 : 0;
            p[1] = (y > height / 2 - 4 && y < height / 2 + 4) ? 180 : 0;
            p[2] = x < width / 2 ? 0 : 220;
        }
    return img;
}

struct Rig {
    VirtualClock clock;
    EmuI2cBus bus{"hdmi-i2c", 400'000, clock};
    std::shared_ptr<VirtualMonitor> monitor;
    std::shared_ptr<Adv7511Model> chip;
    EmuMemory memory{0x2000'0000, 64u << 20};
    EmuDmaAllocator allocator{memory, 4096};
    VtcModel vtcModel{"vtc", core("vtc"), clock};
    ScanoutModel scanoutModel{"scanout", core("scanout"), memory};
    EmuMmioWindow vtcWindow{"vtc", 0x10000, 0x43c9'0000, vtcModel};
    EmuMmioWindow scanoutWindow{"scanout", 0x10000, 0x43ca'0000, scanoutModel};
    drivers::Adv7511 adv{drivers::Adv7511Wiring{&bus}, clock};
    drivers::VtcDriver vtc{vtcWindow, clock};
    drivers::ScanoutDriver scanout{scanoutWindow};
    std::unique_ptr<HdmiCaptureSink> sink;
    std::vector<std::string> log;

    explicit Rig(const char* edidFile)
        : monitor(std::make_shared<VirtualMonitor>(edidBytes(edidFile))),
          chip(std::make_shared<Adv7511Model>("hdmi", bus.root(), monitor))
    {
        REQUIRE(bus.root().attach(0x39, chip));
        vtcModel.onFrameStart([this](int w, int h) { scanoutModel.frameStart(w, h); });
        sink = std::make_unique<HdmiCaptureSink>(vtcModel, scanoutModel, chip.get());
    }

    HdmiOutput output(HdmiOutputConfig config = {})
    {
        return HdmiOutput({&adv, &vtc, &scanout, &allocator}, std::move(config),
                          [this](const std::string& line) { log.push_back(line); });
    }

    // One frame period at a time, polling like the streaming loop.
    void runFrames(HdmiOutput& out, int frames)
    {
        for (int i = 0; i < frames; ++i) {
            const auto period = vtcModel.framePeriod();
            clock.advance(period.count() > 0 ? period : std::chrono::milliseconds(16));
            REQUIRE(out.poll());
        }
    }
};

lut::PanoramaGrid equirect(int w, int h)
{
    return lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, w, h))
        .value();
}

} // namespace

TEST_CASE("the 2408WFP is driven at its preferred 1920x1200 and the sink sees that timing",
          "[hdmi]")
{
    Rig rig("dell-2408wfp-dp.bin");
    auto out = rig.output();
    REQUIRE(out.start());
    REQUIRE(out.running());
    const auto expected = readEdidFile(edidDir / "dell-2408wfp-dp.bin").value().preferred().value();
    CHECK(out.mode()->timing == expected);
    std::vector<WireTiming> accepted;
    for (const auto& mode : out.edid()->modes())
        accepted.push_back(wire(mode.timing));
    rig.sink->accept(accepted);
    rig.runFrames(out, 3);
    CHECK(rig.sink->framesShown() == 3);
    REQUIRE_FALSE(rig.sink->frames().empty());
    const auto& got = rig.sink->frames().back();
    CHECK(got.timing == wire(expected));
    CHECK(got.timing.describe() == "1920x1200 (2080x1235) 154000 kHz +h -v");
    CHECK(got.pixels.width == 1920);
    CHECK(got.pixels.height == 1200);
    CHECK(out.underruns() == 0);
    CHECK((rig.chip->reg(0xaf) & 0x02) == 0); // DVI: no CTA block
}

TEST_CASE("a 2:1 panorama is letterboxed on 16:10 and the capture writes as PNG", "[hdmi]")
{
    Rig rig("dell-2408wfp-dp.bin");
    auto out = rig.output();
    REQUIRE(out.start());
    const auto pano = testPanorama(512, 256);
    REQUIRE(out.present(pano, equirect(512, 256)));
    rig.runFrames(out, 2);
    REQUIRE_FALSE(rig.sink->frames().empty());
    const auto& frame = rig.sink->frames().back().pixels;
    auto img = framebufferToImage(frame.bytes, frame.width, frame.height,
                                  drivers::ScanoutFormat::xrgb8888);
    REQUIRE(img);
    auto px = [&](int x, int y) {
        const auto* p = &img->samples[(std::size_t(y) * img->width + x) * 3];
        return std::array<int, 3>{p[0], p[1], p[2]};
    };
    // 1920x960 picture centred in 1200 lines: 120-line bands.
    CHECK(px(960, 50) == std::array<int, 3>{0, 0, 0});
    CHECK(px(960, 1150) == std::array<int, 3>{0, 0, 0});
    CHECK(px(100, 300)[0] == 200);
    CHECK(px(1800, 300)[2] == 220);
    CHECK(px(100, 600)[1] > 100); // the green band at mid-height
    test::TempDir dir;
    const auto file = std::filesystem::path(dir.path()) / "hdmi-capture.png";
    REQUIRE(image::writePng(file, *img));
    auto back = image::readPng8(file);
    REQUIRE(back);
    CHECK(back->width == 1920);
    CHECK(back->height == 1200);
    CHECK(back->samples == img->samples);
}

TEST_CASE("unplug stops the scan-out; a different monitor plugged in gets its own mode",
          "[hdmi][hotplug]")
{
    Rig rig("dell-2408wfp-dp.bin");
    auto out = rig.output();
    REQUIRE(out.start());
    rig.runFrames(out, 2);
    const auto shownBefore = rig.sink->framesShown();
    CHECK(shownBefore == 2);
    rig.monitor->scheduleUnplug(rig.monitor->frame() + 1);
    rig.monitor->schedulePlug(rig.monitor->frame() + 4, edidBytes("dell-p2415q-hdmi2.0.bin"));
    rig.runFrames(out, 1);
    CHECK_FALSE(out.running());
    CHECK(rig.sink->lastBlankReason() == "transmitter: no monitor: HPD is low");
    rig.clock.advance(std::chrono::milliseconds(50)); // the VTC is stopped: tick the monitor by hand
    rig.monitor->frameTick();
    rig.monitor->frameTick();
    rig.monitor->frameTick(); // plugged: the P2415Q
    REQUIRE(out.poll());
    REQUIRE(out.running());
    CHECK(out.edid()->monitorName == "DELL P2415Q");
    CHECK(out.mode()->timing == ctaVic(16).value());
    CHECK(out.hotPlugs() == 2);
    rig.runFrames(out, 2);
    REQUIRE_FALSE(rig.sink->frames().empty());
    CHECK(rig.sink->frames().back().timing.describe() == "1920x1080 (2200x1125) 148500 kHz +h +v");
    CHECK(rig.chip->reg(0xaf) & 0x02); // HDMI mode for an HDMI sink
    CHECK(std::find(rig.log.begin(), rig.log.end(), "hdmi: monitor unplugged; scan-out stopped") !=
          rig.log.end());
}

TEST_CASE("no monitor at start waits for the plug; a broken EDID gives the fallback mode", "[hdmi]")
{
    Rig rig("dell-2408wfp-dp.bin");
    auto corrupt = edidBytes("dell-2408wfp-dp.bin");
    corrupt[0x40] ^= 0x5a; // checksum now wrong
    rig.monitor->unplug();
    auto out = rig.output();
    REQUIRE(out.start());
    CHECK_FALSE(out.running());
    rig.monitor->plug(corrupt);
    REQUIRE(out.poll());
    REQUIRE(out.running());
    CHECK(out.mode()->fallback);
    CHECK(out.mode()->timing == fallbackTiming());
    CHECK(std::any_of(rig.log.begin(), rig.log.end(), [](const std::string& l) {
        return l.find("EDID rejected") != std::string::npos && l.find("checksum") != std::string::npos;
    }));
}

TEST_CASE("a timing the monitor does not accept shows as a blank frame with the reason", "[hdmi]")
{
    Rig rig("dell-2408wfp-dp.bin");
    HdmiOutputConfig config;
    config.mode = {"1280x720@60", 165000};
    auto out = rig.output(config);
    REQUIRE(out.start());
    rig.sink->accept({wire(ctaVic(16).value())});
    rig.runFrames(out, 2);
    CHECK(rig.sink->framesShown() == 0);
    CHECK(rig.sink->lastBlankReason().find("1280x720 (1650x750) 74250 kHz") != std::string::npos);
}

TEST_CASE("the multi-view layout puts the panorama on top and ROI views below", "[hdmi][layout]")
{
    auto layout = planMultiView(2048, 1024, 1920, 1080, 2);
    CHECK(layout.panorama == Rect{420, 0, 1080, 540}); // 2:1 into the 1920x540 top half
    REQUIRE(layout.views.size() == 2);
    CHECK(layout.views[0] == Rect{0, 540, 960, 540});
    CHECK(layout.views[1] == Rect{960, 540, 960, 540});
    auto crop = planFit(2048, 1024, 1920, 1080, FitMode::crop);
    CHECK(crop.source == Rect{114, 0, 1820, 1024});
    CHECK(crop.destination == Rect{0, 0, 1920, 1080});
    auto box = planFit(2048, 1024, 1920, 1080, FitMode::letterbox);
    CHECK(box.destination == Rect{0, 60, 1920, 960});
}

TEST_CASE("an ROI view looking at the red half shows red, at the blue half blue", "[layout]")
{
    const auto pano = testPanorama(512, 256);
    const auto grid = equirect(512, 256);
    std::vector<std::uint8_t> bytes(64 * 4 * 48);
    Framebuffer fb{bytes, 64, 48, 64 * 4};
    // Longitude +90 degrees (left quarter) is red, -90 degrees blue.
    REQUIRE(drawRectilinear(pano, grid, {1.5707963, 0.3, 0.8}, fb, {0, 0, 64, 48}));
    CHECK(bytes[(10 * 64 + 32) * 4 + 2] == 200); // R
    REQUIRE(drawRectilinear(pano, grid, {-1.5707963, 0.3, 0.8}, fb, {0, 0, 64, 48}));
    CHECK(bytes[(10 * 64 + 32) * 4 + 0] == 220); // B
}

TEST_CASE("stitched views fill their tiles letterboxed from their own pictures, not from the panorama", "[layout][view]")
{
    // A grey panorama; two views of their own colours and aspect (16:9 and 1:1).
    image::Image8 pano{64, 32, 3, std::vector<std::uint8_t>(64 * 32 * 3, 100)};
    image::Image8 wide{32, 18, 3, {}}, square{20, 20, 3, {}};
    for (int i = 0; i < 32 * 18; ++i)
        wide.samples.insert(wide.samples.end(), {250, 0, 0});
    for (int i = 0; i < 20 * 20; ++i)
        square.samples.insert(square.samples.end(), {0, 0, 250});
    std::vector<std::uint8_t> bytes(128 * 4 * 96, 7);
    Framebuffer fb{bytes, 128, 96, 128 * 4};
    const image::Image8* views[] = {&wide, &square};
    composeStitchedViews(pano, views, fb);
    auto px = [&](int x, int y, int c) { return bytes[(std::size_t(y) * 128 + std::size_t(x)) * 4 + std::size_t(c)]; };
    // planMultiView: the panorama letterboxed into the top half, tiles of 64x48 below.
    CHECK(px(64, 24, 1) == 100);
    // The wide view: 64x36 in its 64x48 tile (rows 54..89), red; black bands above and below.
    CHECK(px(32, 72, 2) == 250);
    CHECK(px(32, 72, 0) == 0);
    CHECK(px(32, 50, 2) == 0);
    // The square view: 48x48 centred in the right tile (columns 72..119), blue; black at its sides.
    CHECK(px(96, 72, 0) == 250);
    CHECK(px(66, 72, 0) == 0);
}
