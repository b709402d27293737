// ROI views at source resolution (issue #21 item 4) at 1/8 size: a 160x90 view at 60 degrees
// HFOV stitched from the ring's frames by its own rectilinear LUT is sharper than the same view
// resampled from the 256x128 panorama and closer to a rectilinear rendering of the photo.
// The full-size figures come from build/tests/hal_emu/view_sharpness (by hand).
#include "camhead/calib/rig_import.hpp"
#include "view_quality.hpp"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace camhead;

TEST_CASE("a rectilinear view stitched from the sources beats the panorama's crop", "[view]")
{
    test::ViewScene scene;
    auto photo = image::readLinear(std::filesystem::path(CAMHEAD_DATA_DIR) / "scenes" / "pannellum_examplepano.jpg");
    REQUIRE(photo);
    auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                              calib::RigFormat::camhead);
    REQUIRE(rig);
    scene.photo = std::move(*photo);
    scene.rig = rig->downscaled(8);
    scene.sigmaD = 200.0 / 8;
    auto sphere = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, scene.photo.width, scene.photo.height));
    REQUIRE(sphere);
    scene.sphere = *sphere;
    const auto prepared = test::prepareViewScene(scene, 256);
    INFO(prepared);
    REQUIRE(prepared.empty());
    // A camera's centre, the seam between two cameras, and a pose up and turned away.
    for (const test::ViewPose pose : {test::ViewPose{0, 0, 60}, test::ViewPose{22.5, 0, 60}, test::ViewPose{-135, 5, 60}}) {
        test::ViewFigures f;
        const auto measured = test::measureView(scene, pose, 160, 90, f);
        INFO("yaw " << pose.yawDeg << " pitch " << pose.pitchDeg << ": " << measured << " PSNR view " << f.psnrView
                    << " crop " << f.psnrCrop << " dB, gradient energy view " << f.energyView << " crop "
                    << f.energyCrop << " rendering " << f.energyReference);
        REQUIRE(measured.empty());
        CHECK(f.coveredFraction == 1.0);
        // Measured 22.8 / 23.3 / 31.9 dB for the view, 20.8 / 21.3 / 27.4 for the crop; energy
        // 344 / 291 / 117 against 88 / 75 / 57.
        CHECK(f.psnrView > 21.5);
        CHECK(f.psnrView > f.psnrCrop + 1.0);
        CHECK(f.energyView > 1.8 * f.energyCrop);
        CHECK(f.energyView < 1.2 * f.energyReference); // sharper, not ringing
    }
}
