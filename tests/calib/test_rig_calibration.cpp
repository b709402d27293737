// Rig calibration on the emulator (issue #20 items 3 and 5): a seeded truth rig of the ring8
// at quarter size, its frames rendered by the emulator's sensor renderer from the shared photo,
// calibrated from the nominal rig; the recovered rotations, focal lengths and the seam are much
// closer to the truth than the nominal's. (Full size, more seeds, the hemisphere:
// rig_calibration_sweep.)
#include "rig_frames.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>

using namespace camhead;
using namespace camhead::calib;

namespace {

double maxOf(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double medianOf(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

Rig quarterRing8()
{
    auto rig = loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/ring8-imx219.json", RigFormat::camhead);
    REQUIRE(rig);
    return rig->downscaled(4);
}

} // namespace

TEST_CASE("overlap pairs of the ring8: neighbours, and nothing across the ring", "[calib][rig]")
{
    const Rig rig = quarterRing8();
    const auto pairs = overlappingPairs(rig);
    auto has = [&](unsigned a, unsigned b) {
        return std::any_of(pairs.begin(), pairs.end(), [&](const OverlapPair& p) { return p.a == a && p.b == b; });
    };
    for (unsigned c = 0; c < 8; ++c) {
        INFO(c);
        CHECK(has(std::min(c, (c + 1) % 8), std::max(c, (c + 1) % 8))); // 45 degrees apart
        CHECK_FALSE(has(std::min(c, (c + 4) % 8), std::max(c, (c + 4) % 8))); // back to back
    }
    for (const auto& p : pairs)
        CHECK(p.fraction >= 0.02);
}

TEST_CASE("rig calibration recovers a seeded truth rig from the emulator's frames", "[calib][rig]")
{
    if (!featureMatchingAvailable()) {
        auto r = matchFeatures(quarterRing8(), {}, {});
        REQUIRE_FALSE(r);
        CHECK(r.error().code() == Errc::unsupported);
        return;
    }
    const Rig nominal = quarterRing8();
    PerturbOptions po;
    po.seed = 7;
    po.principalPx = 0.5; // the full-size 2 px in quarter-size pixels
    auto truth = perturbRig(nominal, po);
    REQUIRE(truth);
    const auto scene = test::loadScene(std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg");
    const RigCapture capture = test::renderCapture(truth->truth, *scene);
    const auto pairs = overlappingPairs(nominal);
    auto matches = matchFeatures(nominal, {capture}, pairs);
    REQUIRE(matches);
    auto result = calibrateRig(nominal, *matches); // rotation and focal

    REQUIRE(result);

    const auto before = compareToTruth(nominal, truth->truth);
    const auto after = compareToTruth(result->rig, truth->truth);
    INFO("rotation (aligned) max " << maxOf(before.rotationAlignedDeg) << " -> " << maxOf(after.rotationAlignedDeg)
                                   << " deg, median " << medianOf(before.rotationAlignedDeg) << " -> "
                                   << medianOf(after.rotationAlignedDeg));
    INFO("focal max " << maxOf(before.focalPercent) << " -> " << maxOf(after.focalPercent) << " %, median "
                      << medianOf(before.focalPercent) << " -> " << medianOf(after.focalPercent));
    INFO("seam " << result->seamNominal.rmsPx << " -> " << result->seamCalibrated.rmsPx << " px");
    // Every camera is in a used pair; the eight neighbour pairs at least are used.
    std::size_t used = 0;
    for (const auto& p : result->pairs)
        used += p.used;
    CHECK(used >= 8);
    for (const auto& c : result->cameras) {
        CHECK(c.observations > 50);
        CHECK(c.sigmaRotationDeg > 0);
        CHECK(c.sigmaPrincipalPx == 0); // not refined
    }
    // The rig keeps the nominal's mean orientation (the gauge): the common rotation left between
    // the calibrated rig and the truth is the truth's own mean turn, which overlaps cannot see.
    CHECK(after.commonRotationDeg > 0.01);
    // Much closer to the truth than the nominal was, per camera and overall.
    CHECK(maxOf(after.rotationAlignedDeg) < 0.6 * maxOf(before.rotationAlignedDeg));
    CHECK(medianOf(after.rotationAlignedDeg) < 0.5 * medianOf(before.rotationAlignedDeg));
    // The focal scale is the weak one at quarter size (the full-size sweep recovers it to 0.02 %
    // with the distortion refined): only the typical camera is clearly better, none worse.
    CHECK(medianOf(after.focalPercent) < 0.6 * medianOf(before.focalPercent));
    CHECK(maxOf(after.focalPercent) < maxOf(before.focalPercent));
    CHECK(result->seamCalibrated.rmsPx < 0.4 * result->seamNominal.rmsPx);
    CHECK(result->seamCalibrated.features == result->seamNominal.features);
    // The calibrated rig is the nominal one with only the refined parameters changed.
    for (std::size_t c = 0; c < nominal.cameras.size(); ++c) {
        CHECK(result->rig.cameras[c].cx == nominal.cameras[c].cx);
        CHECK(result->rig.cameras[c].position == nominal.cameras[c].position);
        CHECK(result->rig.cameras[c].vignetting == nominal.cameras[c].vignetting);
        CHECK(result->rig.cameras[c].fx / result->rig.cameras[c].fy == Approx(nominal.cameras[c].fx / nominal.cameras[c].fy));
    }
}

TEST_CASE("rig calibration names the camera it cannot calibrate", "[calib][rig]")
{
    const Rig nominal = quarterRing8();
    // Matches for one pair only: the other cameras have none.
    PairMatches pm;
    pm.pair = {0, 1, 0.3};
    for (int i = 0; i < 20; ++i)
        pm.matches.push_back({{300.0 + i, 150.0}, {100.0 + i, 150.0}});
    auto r = calibrateRig(nominal, {pm});
    REQUIRE_FALSE(r);
    CHECK(r.error().code() == Errc::invalid_argument);
    CHECK(r.error().message().find("camera cam2 overlaps no other camera") != std::string::npos);
    pm.matches.resize(5); // below minMatchesPerPair: the pair is not used, cam0 is named
    r = calibrateRig(nominal, {pm});
    REQUIRE_FALSE(r);
    CHECK(r.error().code() == Errc::refused);
    CHECK(r.error().message().find("too few matches for camera cam0: cam0-cam1 5") != std::string::npos);
}
