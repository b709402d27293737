// Truth rigs: seeded, reproducible, within the amounts asked, and exactly what the rig file keeps.
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace camhead;
using namespace camhead::calib;

namespace {

Rig shipped(const std::string& name)
{
    auto rig = loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs" / (name + ".json"), RigFormat::camhead);
    REQUIRE(rig);
    return *rig;
}

} // namespace

TEST_CASE("a truth rig differs from the nominal by the amounts asked, and survives its file", "[calib][perturb]")
{
    for (const char* name : {"ring8-imx219", "hemisphere49-vga"}) {
        INFO(name);
        const Rig nominal = shipped(name);
        PerturbOptions options;
        options.seed = 42;
        auto perturbed = perturbRig(nominal, options);
        REQUIRE(perturbed);
        // Through the rig file and back, as camheadd --emu-truth-rig reads it.
        auto reread = parseCamheadRig(formatCamheadRig(perturbed->truth), "truth.json");
        REQUIRE(reread);
        REQUIRE(reread->cameras.size() == nominal.cameras.size());
        CHECK(reread->calibrationHash() != nominal.calibrationHash());
        for (std::size_t i = 0; i < nominal.cameras.size(); ++i) {
            const auto& n = nominal.cameras[i];
            const auto& t = reread->cameras[i];
            const auto& c = perturbed->changes[i];
            CHECK(rotationDifferenceDeg(n.rotation, t.rotation) == Approx(0.5).margin(1e-6));
            CHECK((t.position - n.position).norm() * 1000 == Approx(c.positionMm).margin(1e-6));
            CHECK(c.positionMm <= 2.0);
            CHECK(t.fx / n.fx - 1 == Approx(c.focalFraction).margin(1e-9));
            CHECK(std::abs(c.focalFraction) <= 0.01);
            CHECK(std::abs(t.cx - n.cx) <= 2.0);
            CHECK(std::abs(t.cy - n.cy) <= 2.0);
            for (std::size_t v = 0; v < 3; ++v)
                CHECK(std::abs(t.vignetting[v] - n.vignetting[v]) <= 0.05 + 1e-12);
        }
    }
}

TEST_CASE("the same seed gives the same truth rig, another seed another", "[calib][perturb]")
{
    const Rig nominal = shipped("ring8-imx219");
    PerturbOptions a;
    a.seed = 7;
    const auto first = formatCamheadRig(perturbRig(nominal, a)->truth);
    CHECK(formatCamheadRig(perturbRig(nominal, a)->truth) == first);
    PerturbOptions b = a;
    b.seed = 8;
    CHECK(formatCamheadRig(perturbRig(nominal, b)->truth) != first);
    // The axes are spread over the sphere, not one direction for every camera.
    auto rig = perturbRig(nominal, a);
    REQUIRE(rig);
    CHECK(rig->changes[0].axis.dot(rig->changes[1].axis) < 0.999);
    // Zero amounts: the nominal geometry itself.
    PerturbOptions none;
    none.rotationDeg = none.positionMm = none.focalFraction = none.principalPx = none.distortion = none.vignetting = 0;
    auto same = perturbRig(nominal, none);
    REQUIRE(same);
    CHECK(same->truth.calibrationHash() == nominal.calibrationHash());
}

TEST_CASE("a truth rig's gain and colour: seeded draws within the amounts, geometry unchanged", "[calib][perturb]")
{
    const Rig nominal = shipped("ring8-imx219");
    PerturbOptions geometric;
    geometric.seed = 11;
    auto plain = perturbRig(nominal, geometric);
    REQUIRE(plain);
    for (const auto& camera : plain->truth.cameras) { // off by default
        CHECK(camera.gain == 1);
        CHECK(camera.colour == std::array<double, 3>{1, 1, 1});
    }
    PerturbOptions options = geometric;
    options.gainFraction = 0.05;
    options.colourFraction = 0.03;
    auto perturbed = perturbRig(nominal, options);
    REQUIRE(perturbed);
    auto reread = parseCamheadRig(formatCamheadRig(perturbed->truth), "truth.json");
    REQUIRE(reread);
    double spread = 0;
    for (std::size_t i = 0; i < nominal.cameras.size(); ++i) {
        const auto& t = reread->cameras[i];
        const auto& g = plain->truth.cameras[i];
        const auto& c = perturbed->changes[i];
        // The photometric draws come after the geometric ones: the same geometry.
        CHECK(t.rotation == g.rotation);
        CHECK(t.fx == g.fx);
        CHECK(t.vignetting == g.vignetting);
        CHECK(t.gain == Approx(1 + c.gainFraction).epsilon(1e-12));
        CHECK(std::abs(c.gainFraction) <= 0.05);
        for (std::size_t k = 0; k < 3; ++k) {
            CHECK(t.colour[k] == Approx(1 + c.colourFraction[k]).epsilon(1e-12));
            CHECK(std::abs(c.colourFraction[k]) <= 0.03);
        }
        spread = std::max(spread, std::abs(c.gainFraction));
    }
    CHECK(spread > 0.01); // the draws are not all zero
}

TEST_CASE("perturbation amounts that are not build tolerances are refused", "[calib][perturb]")
{
    const Rig nominal = shipped("ring8-imx219");
    PerturbOptions options;
    options.rotationDeg = -1;
    CHECK_FALSE(perturbRig(nominal, options));
    options = {};
    options.focalFraction = 0.6;
    CHECK_FALSE(perturbRig(nominal, options));
    options = {};
    options.positionMm = std::nan("");
    CHECK_FALSE(perturbRig(nominal, options));
    options = {};
    options.gainFraction = 0.5;
    CHECK_FALSE(perturbRig(nominal, options));
    options = {};
    options.colourFraction = -0.01;
    CHECK_FALSE(perturbRig(nominal, options));
}
