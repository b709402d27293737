// Rig calibration over seeded truth rigs (issue #20 items 3 and 5): not a ctest (CPU budget), run by hand:
//
//   build/tests/calib/rig_calibration_sweep [--rig ring8-imx219|hemisphere49-vga|...] [--seeds N]
//       [--first S] [--divisor D] [--refine rotation,focal,principal,distortion] [--panorama W]
//       [--tilt DEG] [--max-iterations N] [--truth-intrinsics]
//
// For each seed: the shipped rig (sensors D times smaller, default 1: full size) perturbed by
// camhead-calib perturb's defaults (0.5 degree per camera, +-1 % focal, +-2 / D px principal point,
// distortion, vignetting), every camera rendered through the truth rig by the emulator's sensor
// renderer (tests/calib/rig_frames.hpp, no noise) from the shared 360-degree photo, calibrated from
// the nominal rig (cameras without a matched overlap kept nominal), and compared with the truth.
// Prints one line per seed (maxima over the calibrated cameras), then over every calibrated camera
// of every seed the median / 90th percentile / max of the rotation error (degrees; as it is and
// after removing the best common rotation, which the overlaps cannot see), the focal error (%) and
// the principal point error (px), for the nominal rig and the calibrated one; the seam error; and
// with --panorama W the PSNR of a W x W/2 panorama (each direction from the camera that sees it
// nearest its axis, vignetting corrected by the rig's model) against the scene, in covered pixels.
// --tilt DEG adds a second capture with the head tipped by DEG about the world y axis (the shared
// photo's sky is blank: a hemisphere's upper rows match nothing in the upright capture).
#include "rig_frames.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

using namespace camhead;

namespace {

struct Distribution {
    std::vector<double> v;
    void add(const std::vector<double>& more) { v.insert(v.end(), more.begin(), more.end()); }
    double quantile(double q) const
    {
        if (v.empty())
            return 0;
        std::vector<double> s = v;
        std::sort(s.begin(), s.end());
        return s[std::min(s.size() - 1, std::size_t(q * double(s.size() - 1) + 0.5))];
    }
    void print(const char* name) const
    {
        std::printf("  %-34s median %8.4f  p90 %8.4f  max %8.4f  (n=%zu)\n", name, quantile(0.5), quantile(0.9),
                    quantile(1.0), v.size());
    }
};

double sqrtGrey(double linear) { return 255 * std::sqrt(std::clamp(linear, 0.0, 1.0)); }

// PSNR (dB, 8-bit sqrt encoding) of the panorama stitched from `frames` with `rig` against the scene.
double panoramaPsnr(const calib::Rig& rig, const calib::RigCapture& frames, const hal::emu::RadianceMap& scene, int width)
{
    const int height = width / 2;
    double se = 0;
    std::size_t covered = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const auto dir = hal::emu::RadianceMap::mapToDirection(x + 0.5, y + 0.5, width, height);
            const Eigen::Vector3d d(dir.x, dir.y, dir.z);
            int best = -1;
            double bestDot = -2;
            Eigen::Vector2d bestPixel;
            for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
                const auto& cam = rig.cameras[c];
                const double dot = cam.opticalAxis().dot(d);
                if (dot <= bestDot || !cam.inFieldOfView(d))
                    continue;
                auto p = cam.project(d);
                if (!p || !cam.inSensor(*p))
                    continue;
                best = int(c);
                bestDot = dot;
                bestPixel = *p;
            }
            if (best < 0)
                continue;
            const auto& im = frames[std::size_t(best)];
            const int x0 = std::min(int(bestPixel.x()), im.width - 2), y0 = std::min(int(bestPixel.y()), im.height - 2);
            const double fx = bestPixel.x() - x0, fy = bestPixel.y() - y0;
            auto at = [&](int xx, int yy) {
                const double g = im.pixels[std::size_t(yy) * std::size_t(im.width) + std::size_t(xx)] / 255.0;
                return g * g;
            };
            const double linear = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
                                  fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
            const double value = sqrtGrey(linear * rig.cameras[std::size_t(best)].vignettingGain(bestPixel));
            const auto r = scene.sample(dir);
            const double reference = sqrtGrey(0.2126 * r.r + 0.7152 * r.g + 0.0722 * r.b);
            se += (value - reference) * (value - reference);
            ++covered;
        }
    return covered ? 10 * std::log10(255.0 * 255.0 / (se / double(covered))) : 0;
}

} // namespace

int main(int argc, char** argv)
{
    std::string rigName = "ring8-imx219";
    int seeds = 5, first = 1, divisor = 1, panorama = 0;
    double tiltDeg = 0;
    bool truthIntrinsics = false;
    calib::CalibrationOptions options;
    options.holdUnmatched = true; // a camera that sees no texture stays nominal (counted)
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "%s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "--rig")
            rigName = value();
        else if (a == "--seeds")
            seeds = std::atoi(value().c_str());
        else if (a == "--first")
            first = std::atoi(value().c_str());
        else if (a == "--divisor")
            divisor = std::max(1, std::atoi(value().c_str()));
        else if (a == "--tilt")
            tiltDeg = std::atof(value().c_str());
        else if (a == "--panorama")
            panorama = std::atoi(value().c_str());
        else if (a == "--truth-intrinsics")
            truthIntrinsics = true;
        else if (a == "--max-iterations")
            options.maxIterations = std::max(1, std::atoi(value().c_str()));
        else if (a == "--refine") {
            const std::string list = value();
            options.refine = {};
            options.refine.rotation = list.find("rotation") != std::string::npos;
            options.refine.focal = list.find("focal") != std::string::npos;
            options.refine.principal = list.find("principal") != std::string::npos;
            options.refine.distortion = list.find("distortion") != std::string::npos;
        } else {
            std::fprintf(stderr, "usage: rig_calibration_sweep [--rig NAME] [--seeds N] [--first S] [--divisor D] "
                                 "[--refine LIST] [--panorama W] [--tilt DEG] [--max-iterations N] [--truth-intrinsics]\n");
            return 2;
        }
    }
    auto loaded = calib::loadRig(std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/" + rigName + ".json", calib::RigFormat::camhead);
    if (!loaded) {
        std::fprintf(stderr, "%s\n", loaded.error().describe().c_str());
        return 2;
    }
    const calib::Rig nominal = loaded->downscaled(divisor);
    const auto scene = test::loadScene(std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg");
    const auto pairs = calib::overlappingPairs(nominal);
    std::printf("rig %s (1/%d: %dx%d), %zu cameras, %zu overlap pairs; refine%s%s%s%s\n", rigName.c_str(), divisor,
                nominal.cameras[0].width, nominal.cameras[0].height, nominal.cameras.size(), pairs.size(),
                options.refine.rotation ? " rotation" : "", options.refine.focal ? " focal" : "",
                options.refine.principal ? " principal" : "", options.refine.distortion ? " distortion" : "");
    Distribution rotBefore, rotAfter, rotAlignedBefore, rotAlignedAfter, focalBefore, focalAfter, ppBefore, ppAfter,
        seamBefore, seamAfter, psnrBefore, psnrAfter;
    int failures = 0;
    std::size_t unmatchedTotal = 0;
    for (int seed = first; seed < first + seeds; ++seed) {
        const auto t0 = std::chrono::steady_clock::now();
        calib::PerturbOptions po;
        po.seed = std::uint64_t(seed);
        po.principalPx /= divisor; // the full-size truth's principal point error, in the smaller pixels
        auto truth = calib::perturbRig(nominal, po);
        if (!truth) {
            std::printf("seed %d: %s\n", seed, truth.error().describe().c_str());
            ++failures;
            continue;
        }
        // --truth-intrinsics: the calibration starts from the nominal extrinsics and the truth's
        // lens (focal, principal point, distortion), as after a per-camera target calibration.
        calib::Rig start = nominal;
        if (truthIntrinsics)
            for (std::size_t c = 0; c < start.cameras.size(); ++c) {
                const auto& t = truth->truth.cameras[c];
                auto& s = start.cameras[c];
                s.fx = t.fx, s.fy = t.fy, s.cx = t.cx, s.cy = t.cy, s.distortion = t.distortion;
            }
        const auto capture = test::renderCapture(truth->truth, *scene);
        std::vector<calib::RigCapture> captures{capture};
        if (tiltDeg != 0) {
            // A second capture with the whole head tipped by tiltDeg about the world y axis (on
            // its side on the tripod): the cameras that saw only sky see the ground and the
            // horizon. The scene directions are free per capture, so the turn need not be known.
            calib::Rig tipped = truth->truth;
            const Eigen::Matrix3d turn = Eigen::AngleAxisd(tiltDeg * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
            for (auto& c : tipped.cameras)
                c.rotation = turn * c.rotation;
            captures.push_back(test::renderCapture(tipped, *scene));
        }
        auto matches = calib::matchFeatures(start, captures, pairs);
        if (!matches) {
            std::printf("seed %d: %s\n", seed, matches.error().describe().c_str());
            return 1;
        }
        std::size_t used = 0;
        for (const auto& m : *matches)
            used += m.matches.size();
        auto result = calib::calibrateRig(start, *matches, options);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!result) {
            std::printf("seed %d: calibration failed: %s\n", seed, result.error().describe().c_str());
            ++failures;
            continue;
        }
        auto before = calib::compareToTruth(start, truth->truth);
        auto after = calib::compareToTruth(result->rig, truth->truth);
        // The distributions are over the cameras that were calibrated: a camera with no matched
        // overlap (it sees only sky) keeps the nominal and is counted apart.
        auto matchedOnly = [&](calib::TruthError& e) {
            for (auto* v : {&e.rotationDeg, &e.rotationAlignedDeg, &e.focalPercent, &e.principalPx}) {
                std::vector<double> kept;
                for (std::size_t c = 0; c < v->size(); ++c)
                    if (!result->cameras[c].unmatched)
                        kept.push_back((*v)[c]);
                *v = kept;
            }
        };
        matchedOnly(before);
        matchedOnly(after);
        rotBefore.add(before.rotationDeg);
        rotAfter.add(after.rotationDeg);
        rotAlignedBefore.add(before.rotationAlignedDeg);
        rotAlignedAfter.add(after.rotationAlignedDeg);
        focalBefore.add(before.focalPercent);
        focalAfter.add(after.focalPercent);
        ppBefore.add(before.principalPx);
        ppAfter.add(after.principalPx);
        seamBefore.v.push_back(result->seamNominal.rmsPx);
        seamAfter.v.push_back(result->seamCalibrated.rmsPx);
        std::size_t held = 0, unmatched = 0;
        for (const auto& c : result->cameras) {
            held += c.principalHeld;
            unmatched += c.unmatched;
        }
        unmatchedTotal += unmatched;
        auto mx = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
        std::printf("seed %3d: %5zu matches, %2d it, rot max %.3f -> %.3f deg (aligned %.3f, common %.3f), focal max "
                    "%.3f -> %.3f %%, pp max %.2f -> %.2f px (%zu held), %zu unmatched, seam %.3f -> %.3f px, %.1f s",
                    seed, used, result->iterations, mx(before.rotationDeg), mx(after.rotationDeg),
                    mx(after.rotationAlignedDeg), after.commonRotationDeg, mx(before.focalPercent),
                    mx(after.focalPercent), mx(before.principalPx), mx(after.principalPx), held, unmatched,
                    result->seamNominal.rmsPx, result->seamCalibrated.rmsPx, seconds);
        Eigen::Vector2d meanPp = Eigen::Vector2d::Zero();
        for (std::size_t c = 0; c < nominal.cameras.size(); ++c)
            meanPp += Eigen::Vector2d(result->rig.cameras[c].cx - truth->truth.cameras[c].cx,
                                      result->rig.cameras[c].cy - truth->truth.cameras[c].cy) /
                      double(nominal.cameras.size());
        std::printf(", mean pp offset %+.2f %+.2f px", meanPp.x(), meanPp.y());
        if (panorama > 0) {
            psnrBefore.v.push_back(panoramaPsnr(start, capture, *scene, panorama));
            psnrAfter.v.push_back(panoramaPsnr(result->rig, capture, *scene, panorama));
            std::printf(", PSNR %.2f -> %.2f dB", psnrBefore.v.back(), psnrAfter.v.back());
        }
        // The cameras furthest off (aligned rotation above 0.1 degree): id, error, observations.
        const auto perCamera = calib::compareToTruth(result->rig, truth->truth);
        std::string worst;
        for (std::size_t c = 0; c < result->cameras.size(); ++c)
            if (!result->cameras[c].unmatched && perCamera.rotationAlignedDeg[c] > 0.1) {
                char line[96];
                std::snprintf(line, sizeof line, " %s %.3f deg (%zu obs, rms %.2f px)", result->cameras[c].id.c_str(),
                              perCamera.rotationAlignedDeg[c], result->cameras[c].observations, result->cameras[c].rmsPx);
                worst += line;
            }
        if (!worst.empty())
            std::printf("\n          above 0.1 deg aligned:%s", worst.c_str());
        std::string unmatchedIds;
        for (const auto& c : result->cameras)
            if (c.unmatched)
                unmatchedIds += " " + c.id;
        if (!unmatchedIds.empty())
            std::printf("\n          without matches (kept nominal):%s", unmatchedIds.c_str());
        std::printf("\n");
        std::fflush(stdout);
    }
    std::printf("over every calibrated camera of %d seed(s) (%d failed; %zu camera(s) without matches left out):\n",
                seeds, failures, unmatchedTotal);
    rotBefore.print("rotation nominal (deg)");
    rotAfter.print("rotation calibrated (deg)");
    rotAlignedBefore.print("rotation nominal, aligned (deg)");
    rotAlignedAfter.print("rotation calibrated, aligned (deg)");
    focalBefore.print("focal nominal (%)");
    focalAfter.print("focal calibrated (%)");
    ppBefore.print("principal point nominal (px)");
    ppAfter.print("principal point calibrated (px)");
    seamBefore.print("seam nominal (px, per seed)");
    seamAfter.print("seam calibrated (px, per seed)");
    if (panorama > 0) {
        psnrBefore.print("panorama PSNR nominal (dB)");
        psnrAfter.print("panorama PSNR calibrated (dB)");
    }
    return failures ? 1 : 0;
}
