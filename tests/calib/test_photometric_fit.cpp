// Per-camera gain and colour from overlaps: a seeded truth rig rendered in-process, fitted back;
// and the gain folded into the LUT's per-contribution gain.
#include "photometric_render.hpp"

#include "camhead/calib/photometric_fit.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"
#include "camhead/lut/lut_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>

#include <filesystem>

using namespace camhead;
using namespace camhead::calib;

namespace {

Rig ring8Eighth()
{
    auto rig = loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/ring8-imx219.json", RigFormat::camhead);
    REQUIRE(rig);
    return rig->downscaled(8);
}

// The truth rig with the nominal photometry: what the fit is given when the geometry and the
// vignetting are known (calibrated before), the gains not.
Rig withoutPhotometry(Rig rig)
{
    for (auto& c : rig.cameras) {
        c.gain = 1;
        c.colour = {1, 1, 1};
    }
    return rig;
}

// The ring8 rig at 1/8 perturbed with `seed` (default geometry, the gain and colour amounts given).
Rig seededTruth(std::uint64_t seed, double gainFraction, double colourFraction)
{
    PerturbOptions options;
    options.seed = seed;
    options.gainFraction = gainFraction;
    options.colourFraction = colourFraction;
    auto truth = perturbRig(ring8Eighth(), options);
    REQUIRE(truth);
    return truth->truth;
}

std::vector<std::array<double, 3>> fittedSensitivity(const PhotometricFit& fit)
{
    std::vector<std::array<double, 3>> out;
    for (const auto& c : fit.cameras)
        out.push_back({c.gain * c.colour[0], c.gain * c.colour[1], c.gain * c.colour[2]});
    return out;
}

} // namespace

TEST_CASE("fitPhotometry recovers a seeded truth rig's gains and colours from the overlaps", "[calib][photometric]")
{
    const Rig truth = seededTruth(5, 0.06, 0.04);
    const auto capture = test::renderPhotometric(truth, 5);
    const Rig given = withoutPhotometry(truth);
    auto fit = fitPhotometry(given, capture.frames);
    REQUIRE(fit);
    const auto expected = test::gaugedSensitivity(truth);
    const auto nominal = test::gaugedSensitivity(given);
    const double before = test::worstSensitivityError(nominal, expected);
    const double after = test::worstSensitivityError(fittedSensitivity(*fit), expected);
    INFO("worst channel sensitivity error: before " << 100 * before << " %, after " << 100 * after << " %; mismatch "
                                                    << fit->mismatchBeforePercent << " % -> " << fit->mismatchAfterPercent
                                                    << " %, " << fit->samples << " samples, " << fit->outliers << " outliers");
    CHECK(before > 0.04); // the truth really is off
    CHECK(after < 0.005);
    // The ring's fisheyes (about 190 degrees each) overlap their neighbours up to 135 degrees
    // away: 3 on each side, 24 pairs.
    CHECK(fit->pairs.size() == 24);
    for (const auto& p : fit->pairs)
        CHECK(p.samples >= 20);
    for (const auto& c : fit->cameras) {
        CHECK(c.fitted);
        CHECK(c.samples > 200);
        CHECK(c.mismatchAfterPercent < c.mismatchBeforePercent);
        CHECK(c.colour[0] * c.colour[1] * c.colour[2] == Approx(1).epsilon(1e-9)); // colour carries no level
    }
    CHECK(fit->mismatchAfterPercent < 0.5 * fit->mismatchBeforePercent);
    // The gauge: mean log gain 0 over the cameras.
    double meanLog = 0;
    for (const auto& c : fit->cameras)
        meanLog += std::log(c.gain);
    CHECK(std::abs(meanLog) < 1e-9);
    // Written into the rig, as camhead-calib photometric does; the file keeps it.
    const Rig calibrated = applyPhotometry(given, *fit);
    auto reread = parseCamheadRig(formatCamheadRig(calibrated), "calibrated.json");
    REQUIRE(reread);
    CHECK(reread->cameras[3].gain == fit->cameras[3].gain);
    CHECK(reread->cameras[3].colour == fit->cameras[3].colour);
}

TEST_CASE("fitPhotometry: a camera without a frame is not fitted; a frame of the wrong size is refused",
          "[calib][photometric]")
{
    const Rig truth = seededTruth(9, 0.05, 0);
    auto capture = test::renderPhotometric(truth, 9);
    const Rig given = withoutPhotometry(truth);
    auto frames = capture.frames;
    frames[4] = {}; // camera 4 missing: the ring is still connected through the other side
    auto fit = fitPhotometry(given, frames);
    REQUIRE(fit);
    CHECK_FALSE(fit->cameras[4].fitted);
    CHECK(fit->cameras[4].gain == 1);
    CHECK(fit->cameras[3].fitted);
    CHECK(fit->pairs.size() == 18); // without camera 4's 6
    // The others relative to each other: the ratio of two fitted cameras is the truth's.
    const double ratio = fit->cameras[2].gain / fit->cameras[6].gain;
    CHECK(ratio == Approx(truth.cameras[2].gain / truth.cameras[6].gain).epsilon(0.005));
    // A rig calibrated before on another scale (every gain 1.3): the fitted cameras keep its
    // mean log gain, so camera 4, not refitted, stays on their scale.
    Rig scaled = given;
    for (auto& camera : scaled.cameras)
        camera.gain = 1.3;
    auto refit = fitPhotometry(scaled, frames);
    REQUIRE(refit);
    double meanLog = 0;
    for (std::size_t i = 0; i < refit->cameras.size(); ++i)
        if (refit->cameras[i].fitted)
            meanLog += std::log(refit->cameras[i].gain) / 7;
    CHECK(meanLog == Approx(std::log(1.3)).margin(1e-9));
    CHECK(refit->cameras[4].gain == 1.3);
    CHECK(refit->cameras[2].gain / refit->cameras[6].gain == Approx(ratio).epsilon(1e-9));

    frames = capture.frames;
    frames[1].width = 100;
    auto bad = fitPhotometry(given, frames);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().code() == Errc::invalid_argument);
    CHECK(bad.error().message().find("cam1") != std::string::npos);
    auto few = fitPhotometry(given, std::span<const PhotometricFrame>(capture.frames).first(3));
    REQUIRE_FALSE(few);
    CHECK(few.error().code() == Errc::invalid_argument);
    // Only one camera: nothing to compare.
    std::vector<PhotometricFrame> lonely(8);
    lonely[0] = capture.frames[0];
    auto none = fitPhotometry(given, lonely);
    REQUIRE_FALSE(none);
    CHECK(none.error().code() == Errc::not_found);
}

TEST_CASE("the LUT folds each camera's gain into its contributions' u2.8 gain, clamped at its maximum",
          "[calib][photometric][lut]")
{
    Rig rig = ring8Eighth();
    const lut::GridParams grid = lut::PanoramaGrid::defaults(lut::GridType::equirect, 128, 64);
    auto panorama = lut::PanoramaGrid::create(grid);
    REQUIRE(panorama);
    lut::BuildOptions options;
    options.threads = 1;
    auto plain = lut::buildLut(rig, *panorama, options);
    REQUIRE(plain);
    rig.cameras[3].gain = 1.25; // brighter than nominal: its samples are scaled down
    rig.cameras[5].gain = 0.2;  // much darker: 5 x its vignetting correction is past u2.8
    auto folded = lut::buildLut(rig, *panorama, options);
    REQUIRE(folded);
    CHECK(folded->lut.calibrationHash != plain->lut.calibrationHash);
    int checked3 = 0, clamped5 = 0, others = 0;
    for (int v = 0; v < grid.height; ++v)
        for (int u = 0; u < grid.width; ++u)
            for (int s = 0; s < plain->lut.k; ++s) {
                const auto a = plain->lut.at(u, v, s);
                const auto b = folded->lut.at(u, v, s);
                REQUIRE(a.camera == b.camera); // the geometry and weights are the same
                REQUIRE(a.weight == b.weight);
                if (a.camera == lut::Contribution::kEmptyCamera)
                    continue;
                if (a.camera == 3) {
                    CHECK(std::abs(b.gainValue() - a.gainValue() / 1.25) <= 1.5 / 256);
                    ++checked3;
                } else if (a.camera == 5) {
                    CHECK(b.gainValue() == Approx(std::min(a.gainValue() * 5, 1023.0 / 256)).margin(5.0 / 256));
                    clamped5 += b.gain == lut::Contribution::kMaxGain;
                } else {
                    CHECK(b.gain == a.gain);
                    ++others;
                }
            }
    CHECK(checked3 > 100);
    CHECK(clamped5 > 0); // 5 x 1/V is past u2.8's 1023/256 everywhere
    CHECK(plain->stats.clampedGains == 0);
    CHECK(folded->stats.clampedGains == std::uint64_t(clamped5));
    CHECK(others > 100);
}

namespace {

// A lens that sees one direction from every pixel, with the given channel sensitivity.
class UniformOptics final : public hal::emu::SensorOptics {
public:
    explicit UniformOptics(std::array<double, 3> sensitivity) : sensitivity_(sensitivity) {}
    int width() const override { return 8; }
    int height() const override { return 8; }
    bool pixelRay(double, double, hal::emu::Direction& d) const override
    {
        d = {1, 0, 0};
        return true;
    }
    double vignetting(double, double) const override { return 1.0; }
    std::array<double, 3> channelSensitivity() const override { return sensitivity_; }

private:
    std::array<double, 3> sensitivity_;
};

std::vector<std::uint16_t> renderUniform(const std::array<double, 3>& sensitivity, bool bayer)
{
    std::vector<float> rgb;
    for (int i = 0; i < 8 * 4; ++i)
        rgb.insert(rgb.end(), {0.2f, 0.3f, 0.4f});
    const hal::emu::RadianceMap scene(8, 4, rgb);
    const UniformOptics optics(sensitivity);
    hal::emu::SensorRenderer renderer;
    renderer.prepare(optics, &scene, bayer);
    hal::emu::SensorPhysics physics;
    physics.noise = false;
    std::vector<std::uint16_t> codes(64);
    renderer.render(physics, 1, [](int) { return 1.0; }, 1.0, nullptr, codes);
    return codes;
}

} // namespace

TEST_CASE("emulated sensors scale the scene's R, G, B by the optics' channel sensitivity", "[calib][photometric]")
{
    // What CalibratedOptics hands the renderer for a rig camera: its gain times its colour.
    const std::array<double, 3> s{1.1 * 1.2, 1.1 * 1.0, 1.1 * 0.8};
    const auto plain = renderUniform({1, 1, 1}, true);
    const auto scaled = renderUniform(s, true);
    const double black = 64;
    CHECK(plain[0] == std::uint16_t(64 + 0.2 * 959 + 0.5)); // the nominal sensor as before
    // RGGB: (0, 0) red, (1, 0) and (0, 1) green, (1, 1) blue.
    CHECK((scaled[0] - black) / (plain[0] - black) == Approx(s[0]).epsilon(0.01));
    CHECK((scaled[1] - black) / (plain[1] - black) == Approx(s[1]).epsilon(0.01));
    CHECK((scaled[8] - black) / (plain[8] - black) == Approx(s[1]).epsilon(0.01));
    CHECK((scaled[9] - black) / (plain[9] - black) == Approx(s[2]).epsilon(0.01));
    // A mono sensor: the luminance of the scaled channels.
    const auto mono = renderUniform(s, false);
    const double luminance = 0.2126 * 0.2 * s[0] + 0.7152 * 0.3 * s[1] + 0.0722 * 0.4 * s[2];
    CHECK(mono[0] - black == Approx(luminance * 959).margin(0.5));
}

TEST_CASE("fitPhotometry on noise-free frames keeps its samples and recovers the gains", "[calib][photometric]")
{
    const Rig truth = seededTruth(2, 0.05, 0.03);
    const auto capture = test::renderPhotometric(truth, 2, 0.0); // only the rounding to codes
    auto fit = fitPhotometry(withoutPhotometry(truth), capture.frames);
    REQUIRE(fit);
    CHECK(fit->outliers < fit->samples / 10);
    CHECK(test::worstSensitivityError(fittedSensitivity(*fit), test::gaugedSensitivity(truth)) < 0.005);
}
