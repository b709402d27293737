// Adaptive Gaussian range term of the stitcher golden model, bit for bit against a
// plain integer implementation of lut-format.md's "Adaptive Gaussian range term".
#include "camhead/calib/rig_import.hpp"
#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"
#include "stitcher_run.hpp"

#include <catch2/catch.hpp>

#include <optional>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace camhead;
using namespace camhead::hal::emu;
namespace st = camhead::regs::panohead::stitcher;

namespace {

constexpr std::uint64_t ddrBase = 0x1000'0000;
constexpr std::uint64_t lutAddr = ddrBase;
constexpr int kCameras = 4, kSide = 4, kK = 4, kWidth = 256;
constexpr std::size_t headerBytes = 256; // roundup(128 + 32 x 4, 64)

struct Slot {
    unsigned camera = 63, px = 0, py = 0;
    std::uint64_t weight = 0, gain = 256;
};
struct Pixel {
    std::vector<Slot> slots; // strongest first
    bool range = true;
};
using Texels = std::array<std::array<std::array<std::uint16_t, 3>, kSide * kSide>, kCameras>;

void put(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint64_t value, int size)
{
    for (int i = 0; i < size; ++i)
        bytes[at + std::size_t(i)] = static_cast<std::uint8_t>(value >> (8 * i));
}

std::vector<std::uint8_t> makeLut(const std::vector<Pixel>& pixels, std::uint16_t sigmaR)
{
    std::vector<std::uint8_t> lut(headerBytes + pixels.size() * kK * 8, 0);
    put(lut, 0, 0x54554c43, 4);
    put(lut, 4, 1, 2);
    put(lut, 6, headerBytes, 2);
    put(lut, 8, pixels.size(), 4);
    put(lut, 12, 1, 4);
    lut[16] = kK;
    lut[17] = kCameras;
    lut[18] = 2; // gaussian
    lut[20] = 8;
    lut[21] = 4;
    lut[22] = 14;
    lut[23] = 8;
    put(lut, 24, pixels.size() * kK * 8, 4);
    put(lut, 44, sigmaR, 2);
    put(lut, 46, 58982, 2); // 0.9: the builder's business, not the IP's
    for (std::size_t p = 0; p < pixels.size(); ++p)
        for (int s = 0; s < kK; ++s) {
            std::uint64_t word = 0x0000003F00000000ull;
            if (std::size_t(s) < pixels[p].slots.size()) {
                const Slot& c = pixels[p].slots[std::size_t(s)];
                word = std::uint64_t(c.px * 16) | std::uint64_t(c.py * 16) << 16 | std::uint64_t(c.camera) << 32 |
                       std::uint64_t(pixels[p].range ? 1 : 0) << 38 | c.weight << 39 | c.gain << 54;
            }
            put(lut, headerBytes + (p * kK + std::size_t(s)) * 8, word, 8);
        }
    put(lut, 28, crc32(std::span<const std::uint8_t>(lut).subspan(headerBytes)), 4);
    return lut;
}

using Sources = test::SourceFrames;

// runStitcherModel, which must succeed.
std::vector<std::uint8_t> runModel(const std::vector<std::uint8_t>& lut, const Sources& sources, std::uint32_t blend,
                                   bool bilinear, std::uint32_t extraCtrl = 0, std::uint32_t mbCtrl = 0)
{
    auto run = test::runStitcherModel(lut, sources, blend, bilinear, extraCtrl, mbCtrl);
    INFO(run.error);
    REQUIRE(run.error.empty());
    return std::move(run.pixels);
}

// The hand-made LUT over the random 4x4 cameras, nearest fetch.
std::vector<std::uint8_t> stitch(const std::vector<Pixel>& pixels, const Texels& texels, std::uint16_t sigmaR,
                                 std::uint32_t blend, std::uint32_t extraCtrl = 0)
{
    Sources sources{kSide, kSide, {}};
    for (const auto& camera : texels) {
        std::vector<std::uint16_t> frame;
        for (const auto& texel : camera)
            frame.insert(frame.end(), texel.begin(), texel.end());
        sources.cameras.push_back(std::move(frame));
    }
    return runModel(makeLut(pixels, sigmaR), sources, blend, false, extraCtrl);
}

// The spec, read literally, one pixel at a time.
std::array<std::uint8_t, 3> expected(const Pixel& pixel, const Texels& texels, std::uint16_t sigmaR, bool adaptive)
{
    const std::size_t n = pixel.slots.size();
    std::vector<std::array<std::uint64_t, 3>> r(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Slot& c = pixel.slots[i];
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const std::uint64_t s = texels[c.camera][c.py * kSide + c.px][ch];
            const std::uint64_t linear = s * 65536 / 4095; // (s - BLACK) 2^16 / (2^BITS - 1 - BLACK)
            r[i][ch] = linear * c.gain / 256;
        }
    }
    std::vector<std::uint64_t> weights(n);
    for (std::size_t i = 0; i < n; ++i)
        weights[i] = pixel.slots[i].weight;
    if (adaptive && pixel.range && sigmaR > 0 && n > 0) {
        auto intensity = [&](std::size_t i) { return (r[i][0] + 2 * r[i][1] + r[i][2]) / 4; };
        const std::uint64_t recip = (4294967296ull + sigmaR / 2) / sigmaR;
        std::vector<std::uint64_t> product(n);
        std::uint64_t sum = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const std::int64_t difference = std::int64_t(intensity(i)) - std::int64_t(intensity(0));
            const std::uint64_t d = std::uint64_t(difference < 0 ? -difference : difference);
            const std::uint64_t index = std::min<std::uint64_t>((d * recip + (1ull << 26)) / (1ull << 27), 255);
            const double x = double(index) / 32;
            const auto rom = std::uint64_t(std::llround(16384 * std::exp(-x * x / 2)));
            product[i] = weights[i] * rom;
            sum += product[i];
        }
        std::uint64_t rest = 16384;
        for (std::size_t i = 1; i < n; ++i) {
            weights[i] = product[i] * 16384 / sum;
            rest -= weights[i];
        }
        weights[0] = rest;
    }
    std::array<std::uint8_t, 3> out{};
    for (std::size_t ch = 0; ch < 3; ++ch) {
        std::uint64_t acc = 0;
        for (std::size_t i = 0; i < n; ++i)
            acc += r[i][ch] * weights[i];
        const std::uint64_t t = std::min<std::uint64_t>(acc / 16384, 65535);
        out[ch] = std::uint8_t((t * 255 + 32767) / 65535);
    }
    return out;
}

// Weights for n slots, strongest first, summing to exactly 16384.
std::vector<std::uint64_t> unityWeights(std::mt19937& random, std::size_t n)
{
    std::vector<std::uint64_t> cuts{0, 16384};
    for (std::size_t i = 1; i < n; ++i)
        cuts.push_back(std::uniform_int_distribution<std::uint64_t>(1, 16383)(random));
    std::sort(cuts.begin(), cuts.end());
    std::vector<std::uint64_t> weights;
    for (std::size_t i = 1; i < cuts.size(); ++i)
        weights.push_back(std::max<std::uint64_t>(cuts[i] - cuts[i - 1], 0));
    std::sort(weights.rbegin(), weights.rend());
    return weights;
}

struct Case {
    std::vector<Pixel> pixels;
    Texels texels{};
};

Case randomCase(std::uint32_t seed, bool saturate)
{
    std::mt19937 random(seed);
    Case c;
    for (auto& camera : c.texels)
        for (auto& texel : camera)
            for (auto& value : texel) {
                const auto roll = std::uniform_int_distribution<int>(0, 9)(random);
                value = std::uint16_t(saturate && roll == 0 ? 4095 : saturate && roll == 1 ? 0
                                                                : std::uniform_int_distribution<int>(0, 4095)(random));
            }
    for (int p = 0; p < kWidth; ++p) {
        Pixel pixel;
        pixel.range = std::uniform_int_distribution<int>(0, 7)(random) != 0;
        const auto n = std::size_t(std::uniform_int_distribution<int>(0, kK)(random)); // 0: uncovered
        const auto weights = unityWeights(random, std::max<std::size_t>(n, 1));
        for (std::size_t i = 0; i < n; ++i) {
            Slot slot;
            slot.camera = unsigned(std::uniform_int_distribution<int>(0, kCameras - 1)(random));
            slot.px = unsigned(std::uniform_int_distribution<int>(0, kSide - 1)(random));
            slot.py = unsigned(std::uniform_int_distribution<int>(0, kSide - 1)(random));
            slot.weight = weights[i];
            slot.gain = std::uniform_int_distribution<std::uint64_t>(saturate ? 700 : 200, saturate ? 1023 : 400)(random);
            pixel.slots.push_back(slot);
        }
        c.pixels.push_back(pixel);
    }
    return c;
}

// Model and spec agree everywhere; returns in how many pixels adaptive differs from plain.
int compare(const Case& c, std::uint16_t sigmaR)
{
    const auto model = stitch(c.pixels, c.texels, sigmaR, st::CTRL::BLEND::GAUSSIAN);
    int differing = 0;
    for (std::size_t p = 0; p < c.pixels.size(); ++p) {
        const auto want = expected(c.pixels[p], c.texels, sigmaR, true);
        const auto plain = expected(c.pixels[p], c.texels, sigmaR, false);
        INFO("pixel " << p << " with " << c.pixels[p].slots.size() << " contributions, range bit "
                      << c.pixels[p].range << ", sigma_r " << sigmaR);
        for (std::size_t ch = 0; ch < 3; ++ch)
            CHECK(int(model[p * 3 + ch]) == int(want[ch]));
        differing += want != plain ? 1 : 0;
    }
    return differing;
}

} // namespace

TEST_CASE("adaptive Gaussian: the model matches the spec bit for bit on random contributions", "[emu][stitcher]")
{
    for (std::uint32_t seed = 1; seed <= 6; ++seed)
        for (const std::uint16_t sigmaR : {std::uint16_t(2185), std::uint16_t(1), std::uint16_t(300),
                                           std::uint16_t(20000), std::uint16_t(65535)}) {
            const int differing = compare(randomCase(seed, seed > 3), sigmaR);
            if (sigmaR < 20000)
                CHECK(differing > kWidth / 4); // the range term is at work, not a no-op
        }
}

TEST_CASE("adaptive Gaussian edge cases: one contribution, equal intensities, saturation", "[emu][stitcher]")
{
    Case c = randomCase(11, false);
    SECTION("one contribution: weight 1.0, the plain result")
    {
        for (auto& pixel : c.pixels) {
            pixel.slots.resize(std::min<std::size_t>(pixel.slots.size(), 1));
            if (!pixel.slots.empty())
                pixel.slots[0].weight = 16384;
            pixel.range = true;
        }
        CHECK(compare(c, 2185) == 0);
        const auto model = stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN);
        for (std::size_t p = 0; p < c.pixels.size(); ++p)
            for (std::size_t ch = 0; ch < 3; ++ch)
                CHECK(model[p * 3 + ch] == expected(c.pixels[p], c.texels, 2185, false)[ch]);
    }
    SECTION("equal intensities: every range weight is 1.0, the plain Gaussian bytes")
    {
        for (auto& camera : c.texels)
            camera = c.texels[0];
        for (auto& pixel : c.pixels)
            for (auto& slot : pixel.slots) {
                slot.px = pixel.slots[0].px;
                slot.py = pixel.slots[0].py;
                slot.gain = pixel.slots[0].gain;
            }
        CHECK(compare(c, 2185) == 0);
        CHECK(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN) ==
              stitch(c.pixels, c.texels, 0, st::CTRL::BLEND::GAUSSIAN));
    }
    SECTION("saturated sources and gains: still the spec, and a saturated outlier is suppressed")
    {
        for (auto& texel : c.texels[1])
            texel = {4095, 4095, 4095};
        for (auto& pixel : c.pixels)
            for (std::size_t i = 0; i < pixel.slots.size(); ++i) {
                pixel.slots[i].camera = i == 0 ? 0 : 1;
                pixel.slots[i].gain = i == 0 ? 256 : 1023;
            }
        compare(c, 2185);
        const auto model = stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN);
        for (std::size_t p = 0; p < c.pixels.size(); ++p) {
            if (c.pixels[p].slots.size() < 2 || !c.pixels[p].range)
                continue;
            // Camera 1 is far brighter than slot 0's camera 0: almost nothing of it is left.
            Pixel alone = c.pixels[p];
            alone.slots.resize(1);
            alone.slots[0].weight = 16384;
            const auto reference = expected(alone, c.texels, 0, false);
            for (std::size_t ch = 0; ch < 3; ++ch)
                CHECK(std::abs(int(model[p * 3 + ch]) - int(reference[ch])) <= 2);
        }
    }
}

TEST_CASE("the range term applies only in GAUSSIAN mode, with the range bit and a sigma_r", "[emu][stitcher]")
{
    const Case c = randomCase(21, false);
    auto plain = [&](const std::vector<std::uint8_t>& model) {
        for (std::size_t p = 0; p < c.pixels.size(); ++p)
            for (std::size_t ch = 0; ch < 3; ++ch)
                if (model[p * 3 + ch] != expected(c.pixels[p], c.texels, 2185, false)[ch])
                    return false;
        return true;
    };
    CHECK(plain(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::FEATHER)));
    CHECK(plain(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::NEAREST)));
    CHECK(plain(stitch(c.pixels, c.texels, 0, st::CTRL::BLEND::GAUSSIAN)));
    Case noBits = c;
    for (auto& pixel : noBits.pixels)
        pixel.range = false;
    CHECK(stitch(noBits.pixels, noBits.texels, 2185, st::CTRL::BLEND::GAUSSIAN) ==
          stitch(noBits.pixels, noBits.texels, 2185, st::CTRL::BLEND::FEATHER));
    CHECK_FALSE(plain(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN)));
    // The HDR merge keeps its code weights: sigma_r changes nothing there.
    const auto hdr = st::CTRL::HDR_ENABLE::make(1);
    CHECK(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN, hdr) ==
          stitch(c.pixels, c.texels, 0, st::CTRL::BLEND::GAUSSIAN, hdr));
    CHECK(stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN, hdr) !=
          stitch(c.pixels, c.texels, 2185, st::CTRL::BLEND::GAUSSIAN)); // and HDR did run
}

namespace {

// The ring at 1/8 of its sensors' size (205 x 154, f = 87.5 px), without vignetting so
// that a uniform scene gives equal codes in every camera.
calib::Rig smallRing()
{
    auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                              calib::RigFormat::camhead);
    REQUIRE(rig);
    for (auto& camera : rig->cameras) {
        camera.width /= 8;
        camera.height /= 8;
        camera.fx /= 8;
        camera.fy /= 8;
        camera.cx = (camera.cx + 0.5) / 8 - 0.5;
        camera.cy = (camera.cy + 0.5) / 8 - 0.5;
        camera.vignetting = {0, 0, 0};
    }
    return *rig;
}

constexpr double kDegree = std::numbers::pi / 180;
constexpr double kSky = 0.3, kObject = 0.95;

// The ring's view of a sky gradient at infinity and a white ball 40 cm away between
// cam0 and cam1 (longitude 22.5, latitude 25 degrees, 3 cm radius), each camera
// rendered from its own position: the ball's parallax between them is about 3 degrees,
// which a LUT that stitches at infinity cannot register.
Sources nearObject(const calib::Rig& rig)
{
    const Eigen::Vector3d ball = 0.4 * Eigen::Vector3d(std::cos(25 * kDegree) * std::cos(22.5 * kDegree),
                                                       std::cos(25 * kDegree) * std::sin(22.5 * kDegree),
                                                       std::sin(25 * kDegree));
    constexpr double radius = 0.03;
    Sources sources{rig.cameras[0].width, rig.cameras[0].height, {}};
    for (const auto& camera : rig.cameras) {
        std::vector<std::uint16_t> frame;
        for (int y = 0; y < camera.height; ++y)
            for (int x = 0; x < camera.width; ++x) {
                const Eigen::Vector3d ray = camera.unproject(Eigen::Vector2d(x, y));
                const Eigen::Vector3d toBall = ball - camera.position;
                const double along = toBall.dot(ray);
                const bool hit = along > 0 && (toBall - along * ray).norm() < radius;
                const double value = hit ? kObject : kSky + 0.2 * ray.z();
                const auto code = std::uint16_t(std::lround(std::clamp(value, 0.0, 1.0) * 4095));
                frame.insert(frame.end(), {code, code, code});
            }
        sources.cameras.push_back(std::move(frame));
    }
    return sources;
}

// The region around the ball: 0..45 degrees of longitude, 5..45 of latitude, 160x144.
std::optional<lut::PanoramaGrid> ballRegion()
{
    auto params = lut::PanoramaGrid::defaults(lut::GridType::equirect, 160, 144);
    params.lonMin = 0;
    params.lonMax = 45 * kDegree;
    params.latMin = 5 * kDegree;
    params.latMax = 45 * kDegree;
    auto grid = lut::PanoramaGrid::create(params);
    REQUIRE(grid);
    return std::move(*grid);
}

struct Ghosting {
    int semiTransparent = 0; // pixels between the sky and the ball, away from both
    double deviation = 0;    // mean |out - strongest camera alone| over the range-term pixels, codes
    int rangePixels = 0;
};

// Ghosting of `blended` against the strongest camera alone (nearest), over the pixels with
// the range bit: a ghost is a see-through copy of the ball, neither sky nor ball.
Ghosting measure(const lut::Lut& lut, const std::vector<std::uint8_t>& blended, const std::vector<std::uint8_t>& nearest,
                 const lut::PanoramaGrid& grid)
{
    Ghosting g;
    double sum = 0;
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            if (!lut.at(u, v, 0).rangeTerm)
                continue;
            const std::size_t i = (std::size_t(v) * std::size_t(lut.grid.width) + std::size_t(u)) * 3;
            ++g.rangePixels;
            sum += std::abs(int(blended[i]) - int(nearest[i]));
            const double sky = (kSky + 0.2 * grid.direction(u, v).z()) * 255, ball = kObject * 255;
            const double value = blended[i];
            if (value > sky + 0.2 * (ball - sky) && value < ball - 0.2 * (ball - sky))
                ++g.semiTransparent;
        }
    g.deviation = sum / std::max(g.rangePixels, 1);
    return g;
}

} // namespace

TEST_CASE("adaptive Gaussian blending shows less of a near object's ghost than plain Gaussian", "[emu][stitcher]")
{
    const auto rig = smallRing();
    const auto sources = nearObject(rig);
    const auto grid = ballRegion();
    auto build = [&](lut::BlendMode blend, double sigmaR) {
        lut::BuildOptions options;
        options.blend = blend;
        options.sigmaD = 25; // the ring's 200 px at 1/8 scale
        options.sigmaR = sigmaR;
        options.threads = 2;
        auto built = lut::buildLut(rig, *grid, options);
        REQUIRE(built);
        auto bytes = lut::serializeLut(built->lut);
        REQUIRE(bytes);
        return std::pair{std::move(built->lut), std::move(*bytes)};
    };
    const auto [adaptiveLut, adaptiveBytes] = build(lut::BlendMode::gaussian, 1.0 / 30);
    const auto [plainLut, plainBytes] = build(lut::BlendMode::gaussian, 0); // sigma_r 0: no range term
    const auto [nearestLut, nearestBytes] = build(lut::BlendMode::nearest, 1.0 / 30);
    CHECK(adaptiveLut.entries == plainLut.entries); // the same weights and range bits: only sigma_r differs
    const auto nearest = runModel(nearestBytes, sources, st::CTRL::BLEND::NEAREST, true);
    const auto adaptive = runModel(adaptiveBytes, sources, st::CTRL::BLEND::GAUSSIAN, true);
    const auto plain = runModel(plainBytes, sources, st::CTRL::BLEND::GAUSSIAN, true);
    const auto a = measure(adaptiveLut, adaptive, nearest, *grid);
    const auto p = measure(adaptiveLut, plain, nearest, *grid);
    INFO("range-term pixels " << a.rangePixels << "; see-through pixels: plain Gaussian " << p.semiTransparent
                              << ", adaptive " << a.semiTransparent << "; mean |out - strongest camera| plain "
                              << p.deviation << ", adaptive " << a.deviation << " codes");
    REQUIRE(a.rangePixels > 1000);
    CHECK(p.semiTransparent > 100);               // the plain blend shows the ghost
    CHECK(a.semiTransparent * 4 < p.semiTransparent); // the range term removes most of it
    CHECK(a.deviation * 2 < p.deviation);
    WARN("ghosting: see-through pixels plain " << p.semiTransparent << ", adaptive " << a.semiTransparent
                                               << "; mean |out - strongest| plain " << p.deviation << ", adaptive "
                                               << a.deviation << " codes over " << a.rangePixels << " pixels");
}

TEST_CASE("multi-band blending in the model: a uniform scene stays uniform, a near object ghosts less", "[emu][stitcher]")
{
    const auto rig = smallRing();
    const auto grid = ballRegion();
    lut::BuildOptions options;
    options.sigmaD = 25;
    options.sigmaR = 0; // plain Gaussian weights (the range bits are set all the same)
    options.threads = 2;
    auto built = lut::buildLut(rig, *grid, options);
    REQUIRE(built);
    auto bytes = lut::serializeLut(built->lut);
    REQUIRE(bytes);
    const std::uint32_t mb4 = st::MB_CTRL::ENABLE::make(1) | st::MB_CTRL::LEVELS::make(4);
    // Every camera sees the same grey: the blend is that grey wherever a camera contributes.
    Sources grey{rig.cameras[0].width, rig.cameras[0].height, {}};
    for (std::size_t c = 0; c < rig.cameras.size(); ++c)
        grey.cameras.emplace_back(std::size_t(grey.width) * std::size_t(grey.height) * 3, std::uint16_t(1500));
    const auto plainGrey = runModel(*bytes, grey, st::CTRL::BLEND::GAUSSIAN, true);
    const auto mbGrey = runModel(*bytes, grey, st::CTRL::BLEND::GAUSSIAN, true, 0, mb4);
    int worst = 0;
    for (std::size_t i = 0; i < plainGrey.size(); ++i)
        worst = std::max(worst, std::abs(int(mbGrey[i]) - int(plainGrey[i])));
    INFO("largest difference on the uniform scene: " << worst << " codes");
    CHECK(worst <= 1);
    // The near ball: the strongest camera's detail, not a see-through mix of both.
    const auto sources = nearObject(rig);
    lut::BuildOptions nearestOptions = options;
    nearestOptions.blend = lut::BlendMode::nearest;
    auto nearestBuilt = lut::buildLut(rig, *grid, nearestOptions);
    REQUIRE(nearestBuilt);
    const auto nearestBytes = lut::serializeLut(nearestBuilt->lut);
    REQUIRE(nearestBytes);
    const auto nearest = runModel(*nearestBytes, sources, st::CTRL::BLEND::NEAREST, true);
    const auto plain = runModel(*bytes, sources, st::CTRL::BLEND::GAUSSIAN, true);
    const auto multiband = runModel(*bytes, sources, st::CTRL::BLEND::GAUSSIAN, true, 0, mb4);
    const auto p = measure(built->lut, plain, nearest, *grid);
    const auto m = measure(built->lut, multiband, nearest, *grid);
    WARN("near ball: see-through pixels Gaussian " << p.semiTransparent << ", multi-band (4 levels) "
                                                    << m.semiTransparent << "; mean |out - strongest| Gaussian "
                                                    << p.deviation << ", multi-band " << m.deviation << " codes");
    CHECK(m.semiTransparent < p.semiTransparent);
}
