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
}
