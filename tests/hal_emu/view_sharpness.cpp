// ROI view sharpness (issue #21 item 4, the done-when): the ring at 1/DIVISOR size looks at the
// shared 360-degree photo; the stitcher model stitches a PANO-wide equirect panorama and, for each
// pose, a WxH rectilinear view from its own LUT. Against an ideal rectilinear camera rendering the
// photo at the view's pose: PSNR and gradient energy of the view and of the same view resampled
// (bilinear) from the panorama. Run by hand, not by ctest:
//   build/tests/hal_emu/view_sharpness [--divisor D] [--pano W] [--size WxH] [--hfov DEG]
//                                      [--pose YAW,PITCH]... [--dump DIR]
#include "camhead/calib/rig_import.hpp"
#include "view_quality.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace camhead;

int main(int argc, char** argv)
{
    int divisor = 1, pano = 2048, width = 1280, height = 720;
    double hfov = 60;
    std::string dump;
    std::vector<test::ViewPose> poses;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&] { return test::optionValue(argc, argv, i); };
        if (a == "--divisor")
            divisor = std::atoi(next());
        else if (a == "--pano")
            pano = std::atoi(next());
        else if (a == "--size") {
            if (std::sscanf(next(), "%dx%d", &width, &height) != 2)
                width = 0;
        } else if (a == "--hfov")
            hfov = std::atof(next());
        else if (a == "--pose") {
            test::ViewPose p;
            if (std::sscanf(next(), "%lf,%lf", &p.yawDeg, &p.pitchDeg) != 2) {
                std::fprintf(stderr, "view_sharpness: --pose YAW,PITCH in degrees\n");
                return 2;
            }
            poses.push_back(p);
        } else if (a == "--dump")
            dump = next();
        else {
            std::fprintf(stderr, "usage: %s [--divisor D] [--pano W] [--size WxH] [--hfov DEG] [--pose YAW,PITCH]... [--dump DIR]\n", argv[0]);
            return 2;
        }
    }
    if (divisor < 1 || pano < 16 || pano % 2 || width < 8 || height < 8 || !(hfov > 1 && hfov < 170)) {
        std::fprintf(stderr, "view_sharpness: --divisor >= 1, an even --pano >= 16, --size at least 8x8, --hfov 1..170\n");
        return 2;
    }
    if (poses.empty()) // camera centres, seams (ring8: cameras every 45 deg), up and down
        poses = {{0, 0, 0}, {22.5, 0, 0}, {100, 10, 0}, {-67.5, -15, 0}, {160, 25, 0}, {-135, 5, 0}};
    for (auto& p : poses)
        p.hfovDeg = hfov;
    test::ViewScene scene;
    auto photo = image::readLinear(std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg");
    auto rig = calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/ring8-imx219.json", calib::RigFormat::camhead);
    if (!photo || !rig) {
        std::fprintf(stderr, "view_sharpness: %s\n", (!photo ? photo.error() : rig.error()).describe().c_str());
        return 1;
    }
    scene.photo = std::move(*photo);
    scene.rig = rig->downscaled(divisor);
    scene.sigmaD = 200.0 / divisor;
    auto sphere = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, scene.photo.width, scene.photo.height));
    if (!sphere) {
        std::fprintf(stderr, "view_sharpness: %s\n", sphere.error().describe().c_str());
        return 1;
    }
    scene.sphere = *sphere;
    if (auto e = test::prepareViewScene(scene, pano); !e.empty()) {
        std::fprintf(stderr, "view_sharpness: %s\n", e.c_str());
        return 1;
    }
    std::printf("view_sharpness: ring8 at 1/%d (%dx%d sensors), %dx%d panorama, %dx%d views at %.1f deg HFOV\n", divisor,
                scene.rig.cameras[0].width, scene.rig.cameras[0].height, scene.panorama->width(), scene.panorama->height(),
                width, height, hfov);
    std::printf("  yaw    pitch  covered   PSNR view  crop (dB)   gradient energy view  crop  rendering   sharpness view  crop\n");
    std::vector<double> psnr, gain;
    for (const auto& pose : poses) {
        test::ViewFigures f;
        if (auto e = test::measureView(scene, pose, width, height, f); !e.empty()) {
            std::fprintf(stderr, "view_sharpness: pose %.1f,%.1f: %s\n", pose.yawDeg, pose.pitchDeg, e.c_str());
            return 1;
        }
        std::printf("  %6.1f %5.1f  %6.1f %%  %7.2f  %7.2f       %10.2f  %7.2f  %7.2f        %6.3f  %6.3f\n", pose.yawDeg,
                    pose.pitchDeg, 100 * f.coveredFraction, f.psnrView, f.psnrCrop, f.energyView, f.energyCrop,
                    f.energyReference, f.sharpnessView(), f.sharpnessCrop());
        psnr.push_back(f.psnrView);
        gain.push_back(f.energyCrop > 0 ? f.energyView / f.energyCrop : 0);
        if (!dump.empty()) {
            const std::string stem = dump + "/view_" + std::to_string(int(std::lround(pose.yawDeg))) + "_" +
                                     std::to_string(int(std::lround(pose.pitchDeg)));
            // Linear 8-bit codes, as the stitcher writes them without tone mapping.
            (void)image::writePng(stem + "_view.png", image::Image8{width, height, 3, f.view});
            (void)image::writePng(stem + "_crop.png", image::Image8{width, height, 3, f.crop});
            (void)image::writePng(stem + "_rendering.png", image::Image8{width, height, 3, f.reference});
        }
    }
    std::sort(psnr.begin(), psnr.end());
    std::sort(gain.begin(), gain.end());
    std::printf("  view PSNR min %.2f median %.2f dB; gradient energy view / crop min %.2f median %.2f\n", psnr.front(),
                psnr[psnr.size() / 2], gain.front(), gain[gain.size() / 2]);
    return 0;
}
