// End to end: emulated sensors view a real 360-degree photo; the firmware stitches it back.
#include "camhead/calib/rig_import.hpp"
#include "camhead/hal/emu/scene.hpp"
#include "camhead/image/image.hpp"
#include "camhead/pipeline/streamer.hpp"
#include "camhead/platform/emu_head.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>

using namespace camhead;

namespace {

const std::filesystem::path sourceDir = CAMHEAD_SOURCE_DIR;
const std::filesystem::path photo =
    std::filesystem::path(CAMHEAD_DATA_DIR) / "scenes" / "pannellum_examplepano.jpg";

// emu-ring8 with its rig scaled to a quarter of the resolution, so the test
// renders 8 x 410 x 308 pixels instead of 8 x 1640 x 1232 (same geometry).
struct SmallRing {
    std::filesystem::path dir;
    calib::Rig rig;
    board::Board board;
};

SmallRing makeSmallRing(const std::string& name)
{
    SmallRing ring;
    ring.dir = std::filesystem::temp_directory_path() / ("camhead-e2e-" + name);
    std::filesystem::create_directories(ring.dir);
    auto rig = calib::loadRig(sourceDir / "bsp/rigs/ring8-imx219.json", calib::RigFormat::camhead);
    REQUIRE(rig);
    for (auto& camera : rig->cameras) {
        camera.width /= 4;
        camera.height /= 4;
        camera.fx /= 4;
        camera.fy /= 4;
        camera.cx = (camera.cx + 0.5) / 4 - 0.5;
        camera.cy = (camera.cy + 0.5) / 4 - 0.5;
    }
    REQUIRE(rig->validate());
    std::ofstream(ring.dir / "rig.json") << calib::formatCamheadRig(*rig);
    std::ifstream in(sourceDir / "bsp/emu-ring8/board.json");
    auto doc = nlohmann::json::parse(in);
    doc["rig"] = "rig.json";
    // Other files the board names stay where they are (relative to the board's own folder).
    if (doc.contains("hdmi") && doc["hdmi"].contains("emu_monitor_edid"))
        doc["hdmi"]["emu_monitor_edid"] =
            (sourceDir / "bsp/emu-ring8" / doc["hdmi"]["emu_monitor_edid"].get<std::string>()).lexically_normal().string();
    std::ofstream(ring.dir / "board.json") << doc.dump(2);
    auto board = board::loadBoardFile(ring.dir / "board.json");
    REQUIRE(board);
    ring.rig = *rig;
    ring.board = *board;
    return ring;
}

struct Stitched {
    image::Image8 panorama;
    double psnr = 0;
    double seamGradient = 0;  // mean |luma gradient| across camera boundaries
    double otherGradient = 0; // mean |luma gradient| elsewhere
    std::size_t covered = 0;
};

double luma(const std::uint8_t* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

// Which camera is most central for a direction (-1: none sees it).
int owner(const calib::Rig& rig, const Eigen::Vector3d& d)
{
    int best = -1;
    double bestDot = -2;
    for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
        const auto& c = rig.cameras[i];
        if (!c.inFieldOfView(d))
            continue;
        auto p = c.project(d);
        if (!p || !c.inSensor(*p))
            continue;
        if (c.opticalAxis().dot(d) > bestDot) {
            bestDot = c.opticalAxis().dot(d);
            best = int(i);
        }
    }
    return best;
}

// The photo, decoded once and box-filtered 4x to 1024 x 512: the quarter-size
// sensors resolve about 1100 pixels around, so finer detail would only alias.
std::shared_ptr<hal::emu::RadianceMap> scene()
{
    static std::shared_ptr<hal::emu::RadianceMap> map = [] {
        auto full = image::readLinear(photo);
        REQUIRE(full);
        const int f = 4, w = full->width / f, h = full->height / f;
        std::vector<float> rgb(std::size_t(w) * h * 3, 0.0f);
        for (int y = 0; y < full->height; ++y)
            for (int x = 0; x < full->width; ++x)
                for (int c = 0; c < 3; ++c)
                    rgb[(std::size_t(y / f) * w + x / f) * 3 + c] += full->at(x, y, c) / (f * f);
        return std::make_shared<hal::emu::RadianceMap>(w, h, std::move(rgb));
    }();
    return map;
}

Stitched stitch(lut::BlendMode blend, std::uint64_t seed, const std::string& name, bool noise = true)
{
    auto ring = makeSmallRing(name);
    auto map = scene();
    platform::EmuOptions options;
    options.scene = map;
    options.physics.seed = seed;
    options.physics.noise = noise;
    auto head = platform::EmuHead::create(ring.board, options);
    REQUIRE(head);
    auto report = pipeline::bringUp(**head);
    REQUIRE(report);
    REQUIRE(report->sensorsUp() == 8);
    pipeline::Streamer streamer(**head, *report, ring.rig);
    pipeline::StreamConfig config;
    config.width = 512;
    config.height = 256;
    config.blend = blend;
    config.exposureUs = 10'000;
    REQUIRE(streamer.start(config));
    Stitched out;
    REQUIRE(streamer.frame(out.panorama));
    REQUIRE(streamer.frame(out.panorama));

    // Ground truth: the photo resampled to the same grid, sRGB-encoded.
    double squared = 0;
    double seamSum = 0, otherSum = 0;
    std::size_t seamCount = 0, otherCount = 0;
    const int w = out.panorama.width, h = out.panorama.height;
    std::vector<int> owners(std::size_t(w) * h);
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
            const auto d = hal::emu::RadianceMap::mapToDirection(u + 0.5, v + 0.5, w, h);
            owners[std::size_t(v) * w + u] = owner(ring.rig, {d.x, d.y, d.z});
        }
    for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
            const int o = owners[std::size_t(v) * w + u];
            if (o < 0)
                continue;
            const auto d = hal::emu::RadianceMap::mapToDirection(u + 0.5, v + 0.5, w, h);
            const auto truth = map->sample(d);
            auto enc = [](float linear) {
                return 255.0 * image::linearToSrgb(std::clamp(linear, 0.0f, 1.0f));
            };
            const double truthLuma = 0.2126 * enc(truth.r) + 0.7152 * enc(truth.g) + 0.0722 * enc(truth.b);
            const std::uint8_t* p = &out.panorama.samples[(std::size_t(v) * w + u) * 3];
            squared += (luma(p) - truthLuma) * (luma(p) - truthLuma);
            ++out.covered;
            if (u + 1 < w && owners[std::size_t(v) * w + u + 1] >= 0) {
                const double g = std::abs(luma(p + 3) - luma(p));
                if (owners[std::size_t(v) * w + u + 1] != o) {
                    seamSum += g;
                    ++seamCount;
                } else {
                    otherSum += g;
                    ++otherCount;
                }
            }
        }
    out.psnr = 10 * std::log10(255.0 * 255.0 / (squared / double(out.covered)));
    out.seamGradient = seamSum / double(std::max<std::size_t>(seamCount, 1));
    out.otherGradient = otherSum / double(std::max<std::size_t>(otherCount, 1));
    std::filesystem::remove_all(ring.dir);
    return out;
}

} // namespace

TEST_CASE("a feathered stitch of the real photo matches it above 30 dB", "[e2e][stitch]")
{
    auto result = stitch(lut::BlendMode::feather, 1, "feather");
    INFO("PSNR " << result.psnr << " dB over " << result.covered << " pixels; seam gradient "
                 << result.seamGradient << " vs " << result.otherGradient);
    CHECK(result.psnr >= 30.0);
    CHECK(result.covered > 512u * 256u / 3);
    // A visible seam would make gradients across camera boundaries larger.
    CHECK(result.seamGradient < 1.5 * result.otherGradient);
    const auto out = std::filesystem::path(CAMHEAD_BINARY_DIR) / "e2e-feather.png";
    CHECK(image::writePng(out, result.panorama));
}

TEST_CASE("a Gaussian-blended stitch of the real photo matches it above 30 dB", "[e2e][stitch]")
{
    auto result = stitch(lut::BlendMode::gaussian, 1, "gaussian");
    INFO("PSNR " << result.psnr << " dB; seam gradient " << result.seamGradient << " vs "
                 << result.otherGradient);
    CHECK(result.psnr >= 30.0);
    CHECK(result.seamGradient < 1.5 * result.otherGradient);
}

TEST_CASE("two runs with the same seed give identical panoramas", "[e2e][determinism]")
{
    auto a = stitch(lut::BlendMode::feather, 42, "det-a");
    auto b = stitch(lut::BlendMode::feather, 42, "det-b");
    CHECK(a.panorama.samples == b.panorama.samples);
    // ... and the noise really is in the picture: another seed differs.
    auto c = stitch(lut::BlendMode::feather, 1, "det-c");
    CHECK(a.panorama.samples != c.panorama.samples);
}
