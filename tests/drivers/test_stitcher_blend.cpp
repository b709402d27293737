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

std::vector<std::uint8_t> ringLut(lut::BlendMode blend)
{
    auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                              calib::RigFormat::camhead);
    REQUIRE(rig);
    auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, 64, 32));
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
