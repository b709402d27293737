// StitcherDriver writes CTRL.BLEND from the LUT header's BLEND with every START (the field
// must match the LUT, lut-header.json): without it the adaptive Gaussian range term of a
// GAUSSIAN LUT with sigma_r never turned on through the firmware.
#include "camhead/calib/rig_import.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/regs/lut_format.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace camhead;
namespace st = camhead::regs::panohead::stitcher;

namespace {

// The ring's LUT of `params` (a 64x32 equirect panorama unless given), the rig at 1/divisor.
std::vector<std::uint8_t> ringLut(lut::BlendMode blend,
                                  const lut::GridParams& params = lut::PanoramaGrid::defaults(lut::GridType::equirect, 64, 32),
                                  int divisor = 1)
{
    auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                              calib::RigFormat::camhead);
    REQUIRE(rig);
    *rig = rig->downscaled(divisor);
    auto grid = lut::PanoramaGrid::create(params);
    REQUIRE(grid);
    lut::BuildOptions options;
    options.blend = blend;
    options.k = 2;
    auto built = lut::buildLut(*rig, *grid, options);
    REQUIRE(built);
    auto bytes = lut::serializeLut(built->lut);
    REQUIRE(bytes);
    return *bytes;
}

// The driver on the stitcher model: a 64 KiB source frame and two 64x32 framebuffers.
struct Bench {
    hal::emu::EmuMemory memory{0x1000'0000, 32u << 20};
    hal::emu::EmuDmaAllocator dma{memory, 4096};
    hal::emu::StitcherModel model{"stitcher", *regs::findDesign("panohead")->findIpCore("stitcher"), memory, 4, {}};
    hal::emu::EmuMmioWindow window{"stitcher", 0x10000, 0x43c90000, model};
    drivers::StitcherDriver driver{window, nullptr, dma};
    Result<std::unique_ptr<hal::DmaBuffer>> frame = dma.allocate(64 * 1024, "cam");
    Result<std::unique_ptr<hal::DmaBuffer>> fb0 = dma.allocate(64 * 32 * 3 + 4096, "fb");
    Result<std::unique_ptr<hal::DmaBuffer>> fb1 = dma.allocate(64 * 32 * 3 + 4096, "fb");

    drivers::StitcherOutput output()
    {
        REQUIRE((frame && fb0 && fb1));
        drivers::StitcherOutput out;
        out.framebuffers = {fb0->get(), fb1->get()};
        return out;
    }
};

} // namespace

TEST_CASE("the stitcher driver starts every frame in the LUT's blend mode")
{
    Bench bench;
    auto& [memory, dma, model, window, driver, frame, fb0, fb1] = bench;
    drivers::StitcherOutput out = bench.output();
    for (const auto& [blend, field] : {std::pair{lut::BlendMode::nearest, st::CTRL::BLEND::NEAREST},
                                       std::pair{lut::BlendMode::feather, st::CTRL::BLEND::FEATHER},
                                       std::pair{lut::BlendMode::gaussian, st::CTRL::BLEND::GAUSSIAN}}) {
        INFO("blend " << field);
        REQUIRE(driver.loadLut(ringLut(blend), 4));
        REQUIRE(driver.configureSources({32, 32, 256, 64, 10}));
        REQUIRE(driver.configureOutput(out));
        const std::vector<std::uint64_t> sources(8, (*frame)->busAddress());
        REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
        auto ctrl = window.read32(st::CTRL::offset);
        REQUIRE(ctrl);
        CHECK(st::CTRL::BLEND::get(*ctrl) == field);
    }
    // A header blend mode the IP does not have is refused at load, not started.
    auto bad = ringLut(lut::BlendMode::feather);
    lutfmt::header::BLEND::write(bad, 3);
    auto refused = driver.loadLut(bad, 4);
    REQUIRE_FALSE(refused);
    CHECK_THAT(refused.error().message(), Catch::Contains("blend mode 3"));
}

TEST_CASE("the stitcher driver writes MB_CTRL from StitcherOutput and refuses it with the HDR merge")
{
    Bench bench;
    auto& [memory, dma, model, window, driver, frame, fb0, fb1] = bench;
    drivers::StitcherOutput out = bench.output();
    out.multibandLevels = 3;
    REQUIRE(driver.loadLut(ringLut(lut::BlendMode::gaussian), 4));
    REQUIRE(driver.configureSources({32, 32, 256, 64, 10}));
    REQUIRE(driver.configureOutput(out));
    auto mb = window.read32(st::MB_CTRL::offset);
    REQUIRE(mb);
    CHECK(st::MB_CTRL::ENABLE::get(*mb) == 1);
    CHECK(st::MB_CTRL::LEVELS::get(*mb) == 3);
    const std::vector<std::uint64_t> sources(8, (*frame)->busAddress());
    REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
    drivers::StitcherHdr hdr;
    hdr.enable = true;
    auto refused = driver.configureHdr(hdr);
    REQUIRE_FALSE(refused);
    CHECK_THAT(refused.error().message(), Catch::Contains("multi-band"));
    out.multibandLevels = 7;
    CHECK_FALSE(driver.configureOutput(out));
    out.multibandLevels = 0;
    REQUIRE(driver.configureOutput(out));
    mb = window.read32(st::MB_CTRL::offset);
    REQUIRE(mb);
    CHECK(st::MB_CTRL::ENABLE::get(*mb) == 0);
}

namespace {

// Bytes of framebuffer `fb` (rows of width x 3 at `stride`).
std::vector<std::uint8_t> pixels(const hal::DmaBuffer& fb, int width, int height, std::uint32_t stride)
{
    std::vector<std::uint8_t> out;
    for (int y = 0; y < height; ++y)
        out.insert(out.end(), fb.cpu() + std::size_t(y) * stride, fb.cpu() + std::size_t(y) * stride + std::size_t(width) * 3);
    return out;
}

// 10-bit codes above black 64 that vary along and across the lines.
void pattern(hal::DmaBuffer& frame)
{
    for (std::size_t i = 0; i + 1 < frame.size(); i += 2) {
        const std::uint16_t code = std::uint16_t(64 + (i * 7 + (i / 256) * 13) % 960);
        frame.cpu()[i] = std::uint8_t(code);
        frame.cpu()[i + 1] = std::uint8_t(code >> 8);
    }
}

} // namespace

TEST_CASE("the stitcher driver runs the panorama and then each view as LUT jobs of one frame", "[view]")
{
    // The ring at 1/50 (33x25 sensors), every camera on one patterned source frame.
    constexpr int divisor = 50;
    lut::GridParams viewGrid;
    viewGrid.type = lut::GridType::rectilinear;
    viewGrid.width = 40;
    viewGrid.height = 24;
    viewGrid.yaw = 0.4;
    viewGrid.pitch = 0.1;
    viewGrid.hfov = 1.0;
    const auto panoramaLut = ringLut(lut::BlendMode::gaussian, lut::PanoramaGrid::defaults(lut::GridType::equirect, 64, 32), divisor);
    const auto viewLut = ringLut(lut::BlendMode::gaussian, viewGrid, divisor);
    const drivers::StitcherSources geometry{33, 25, 256, 64, 10};
    // One frame of `lut` alone, as the panorama: what each job must reproduce.
    auto alone = [&](const std::vector<std::uint8_t>& lut, int width, int height) {
        Bench bench;
        auto& [memory, dma, model, window, driver, frame, fb0, fb1] = bench;
        pattern(**frame);
        REQUIRE(driver.loadLut(lut, 4));
        REQUIRE(driver.configureSources(geometry));
        REQUIRE(driver.configureOutput(bench.output()));
        REQUIRE(driver.stitch(std::vector<std::uint64_t>(8, (*frame)->busAddress()), hal::Nanos(1'000'000'000)));
        return pixels(driver.lastFramebuffer() ? **fb1 : **fb0, width, height, driver.outputStride());
    };
    const auto panoramaAlone = alone(panoramaLut, 64, 32);
    const auto viewAlone = alone(viewLut, 40, 24);
    REQUIRE(std::count(viewAlone.begin(), viewAlone.end(), 0) < std::ptrdiff_t(viewAlone.size() / 2));

    Bench bench;
    auto& [memory, dma, model, window, driver, frame, fb0, fb1] = bench;
    pattern(**frame);
    auto v0 = dma.allocate(64 * 24 * 3 + 4096, "view fb");
    auto v1 = dma.allocate(64 * 24 * 3 + 4096, "view fb");
    REQUIRE((v0 && v1));
    drivers::StitcherViewOutput viewOut;
    viewOut.framebuffers = {v0->get(), v1->get()};
    // A view before the panorama's LUT and output is refused.
    CHECK_FALSE(driver.addView(viewLut, 4, viewOut));
    REQUIRE(driver.loadLut(panoramaLut, 4));
    REQUIRE(driver.configureSources(geometry));
    REQUIRE(driver.configureOutput(bench.output()));
    auto index = driver.addView(viewLut, 4, viewOut);
    REQUIRE(index);
    CHECK(*index == 0);
    CHECK(driver.viewWidth(0) == 40);
    CHECK(driver.viewStride(0) == 128);
    const std::vector<std::uint64_t> sources(8, (*frame)->busAddress());
    for (unsigned f = 0; f < 3; ++f) {
        INFO("frame " << f);
        REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
        CHECK(driver.lastFramebuffer() == f % 2);
        CHECK(driver.viewLastFramebuffer(0) == f % 2);
        const auto& panoramaFb = driver.lastFramebuffer() ? **fb1 : **fb0;
        const auto& viewFb = driver.viewLastFramebuffer(0) ? **v1 : **v0;
        CHECK(pixels(panoramaFb, 64, 32, driver.outputStride()) == panoramaAlone);
        CHECK(pixels(viewFb, 40, 24, driver.viewStride(0)) == viewAlone);
        // Per job: the panorama's and the view's own counters.
        REQUIRE(driver.lastJobs().size() == 2);
        CHECK(driver.lastJobs()[0].perf.ddrWriteBytes == 64 * 32 * 3);
        CHECK(driver.lastJobs()[1].width == 40);
        CHECK(driver.lastJobs()[1].perf.ddrWriteBytes == 40 * 24 * 3);
        CHECK(driver.lastJobs()[1].perf.cycles >= 40 * 24);
    }
    // A LUT of another size cannot replace the view's (its framebuffers are sized for it);
    // the view keeps stitching from its old LUT.
    auto refused = driver.replaceViewLut(0, panoramaLut, 4);
    REQUIRE_FALSE(refused);
    CHECK_THAT(refused.error().message(), Catch::Contains("40x24"));
    CHECK_FALSE(driver.replaceViewLut(1, viewLut, 4));
    REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
    CHECK(pixels(driver.viewLastFramebuffer(0) ? **v1 : **v0, 40, 24, driver.viewStride(0)) == viewAlone);
    // The view moved: its next frame comes from the new LUT.
    viewGrid.yaw = -0.4;
    const auto movedLut = ringLut(lut::BlendMode::gaussian, viewGrid, divisor);
    const auto movedAlone = alone(movedLut, 40, 24);
    REQUIRE(movedAlone != viewAlone);
    REQUIRE(driver.replaceViewLut(0, movedLut, 4));
    REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
    CHECK(pixels(driver.viewLastFramebuffer(0) ? **v1 : **v0, 40, 24, driver.viewStride(0)) == movedAlone);
    // Without views the panorama's registers are programmed again: the same panorama.
    driver.clearViews();
    REQUIRE(driver.stitch(sources, hal::Nanos(1'000'000'000)));
    CHECK(driver.lastJobs().size() == 1);
    CHECK(pixels(driver.lastFramebuffer() ? **fb1 : **fb0, 64, 32, driver.outputStride()) == panoramaAlone);
}
