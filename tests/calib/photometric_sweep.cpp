// The photometric fit over many seeded truth rigs (run by hand, not by ctest: CPU budget):
//   build/tests/calib/photometric_sweep [--seeds N] [--gain-percent G] [--colour-percent C]
//                                       [--rig bsp/rigs/NAME.json] [--divisor D]
// Each seed perturbs the rig (default ring8-imx219) at 1/D resolution (default 8) (geometry as PerturbOptions' defaults,
// gain and colour by the amounts given), renders it in-process (photometric_render.hpp) and
// fits it three times: with the truth geometry and vignetting (as after geometric and
// vignetting calibration), with the nominal rig (0.5 degrees off per camera, its vignetting
// off too), and with the truth geometry but the nominal vignetting. Prints, per seed, the
// worst per-channel sensitivity error over the cameras before (the nominal gains 1) and after
// the first two fits, then the distribution (median, 90th percentile, worst) of each.
//   build/tests/calib/photometric_sweep --capture DIR/frame-NNNNNN --rig RIG --truth TRUTH
// fits one capture camheadd --emu-truth-rig TRUTH --output raw:DIR wrote (the emulator's own
// sensors, receivers and demosaic) with RIG, and prints the same error against TRUTH.
//   build/tests/calib/photometric_sweep --compare REFERENCE.png A.png [B.png ...]
// PSNR (linear light, over the reference's non-black pixels) and the RMS of the luminance
// ratio's log of panoramas against a reference (the panorama of the LUT built from the truth
// rig): how much closer the calibrated rig's panorama is than the nominal rig's.
#include "photometric_render.hpp"
#include "raw_frames.hpp"

#include "camhead/image/image.hpp"

#include "camhead/calib/photometric_fit.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace camhead;
using namespace camhead::calib;

namespace {

std::vector<std::array<double, 3>> sensitivity(const PhotometricFit& fit)
{
    std::vector<std::array<double, 3>> out;
    for (const auto& c : fit.cameras)
        out.push_back({c.gain * c.colour[0], c.gain * c.colour[1], c.gain * c.colour[2]});
    return out;
}

Rig plainPhotometry(Rig rig)
{
    for (auto& c : rig.cameras) {
        c.gain = 1;
        c.colour = {1, 1, 1};
    }
    return rig;
}

void summary(const char* name, std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    const auto at = [&](double q) { return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))]; };
    std::printf("%-28s median %6.3f %%  p90 %6.3f %%  worst %6.3f %%\n", name, 100 * at(0.5), 100 * at(0.9),
                100 * v.back());
}

// One capture of the emulator against its truth rig.
int fitCapture(const std::string& dir, const std::string& rigFile, const std::string& truthFile)
{
    auto rig = loadRig(rigFile, RigFormat::camhead);
    auto truth = loadRig(truthFile, RigFormat::camhead);
    if (!rig || !truth) {
        std::fprintf(stderr, "%s\n", (!rig ? rig : truth).error().message().c_str());
        return 1;
    }
    auto raw = calibcli::loadRawFrames(dir, rig->cameras.size());
    if (!raw) {
        std::fprintf(stderr, "%s\n", raw.error().message().c_str());
        return 1;
    }
    std::vector<PhotometricFrame> frames(rig->cameras.size());
    for (const auto& f : raw->cameras)
        frames[f.slot] = {f.width, f.height, f.rgb, raw->black, raw->white, f.exposureUs * f.gain};
    auto fit = fitPhotometry(*rig, frames);
    if (!fit) {
        std::fprintf(stderr, "%s\n", fit.error().message().c_str());
        return 1;
    }
    const auto expected = test::gaugedSensitivity(*truth);
    std::printf("capture %s: %zu samples, %zu pairs, %zu outliers, mismatch %.2f %% -> %.2f %%\n", dir.c_str(),
                fit->samples, fit->pairs.size(), fit->outliers, fit->mismatchBeforePercent, fit->mismatchAfterPercent);
    std::printf("camera  truth r g b (gauged)        fitted r g b                 error %%\n");
    const auto got = sensitivity(*fit);
    for (std::size_t i = 0; i < got.size(); ++i) {
        double worst = 0;
        for (std::size_t k = 0; k < 3; ++k)
            worst = std::max(worst, std::abs(got[i][k] / expected[i][k] - 1));
        std::printf("%-6s  %.4f %.4f %.4f   %.4f %.4f %.4f   %.3f\n", fit->cameras[i].id.c_str(), expected[i][0],
                    expected[i][1], expected[i][2], got[i][0], got[i][1], got[i][2], 100 * worst);
    }
    std::printf("worst per-channel sensitivity error: before (gains 1) %.3f %%, after %.3f %%\n",
                100 * test::worstSensitivityError(test::gaugedSensitivity(plainPhotometry(*truth)), expected),
                100 * test::worstSensitivityError(got, expected));
    return 0;
}

int compare(int argc, char** argv)
{
    auto reference = image::readLinear(argv[2]);
    if (!reference || reference->channels != 3) {
        std::fprintf(stderr, "%s: not an RGB image\n", argv[2]);
        return 1;
    }
    for (int f = 3; f < argc; ++f) {
        auto other = image::readLinear(argv[f]);
        if (!other || other->width != reference->width || other->height != reference->height ||
            other->channels != 3) {
            std::fprintf(stderr, "%s: not an RGB image the reference's size\n", argv[f]);
            return 1;
        }
        double squares = 0, logSquares = 0, logSum = 0;
        std::size_t pixels = 0, ratios = 0;
        for (int y = 0; y < reference->height; ++y)
            for (int x = 0; x < reference->width; ++x) {
                double lr = 0, lo = 0, se = 0;
                for (int c = 0; c < 3; ++c) {
                    const double r = reference->at(x, y, c), o = other->at(x, y, c);
                    se += (r - o) * (r - o);
                    lr += r;
                    lo += o;
                }
                if (lr <= 0)
                    continue; // not covered
                squares += se / 3;
                ++pixels;
                if (lr > 0.03 && lo > 0.03) { // clear of the 8-bit quantisation near black
                    logSquares += std::log(lo / lr) * std::log(lo / lr);
                    logSum += std::log(lo / lr);
                    ++ratios;
                }
            }
        const double mse = squares / double(std::max<std::size_t>(pixels, 1));
        const double n = double(std::max<std::size_t>(ratios, 1));
        const double meanLog = logSum / n;
        // Without the mean (a level the overlaps cannot see: the fit's gauge against the truth's).
        std::printf("%s: PSNR %.2f dB over %zu covered pixels, luminance ratio RMS %.3f %% (level %+.3f %%, "
                    "RMS %.3f %% without it)\n",
                    argv[f], 10 * std::log10(1 / std::max(mse, 1e-20)), pixels, 100 * std::sqrt(logSquares / n),
                    100 * std::expm1(meanLog), 100 * std::sqrt(std::max(0.0, logSquares / n - meanLog * meanLog)));
    }
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc >= 4 && std::string(argv[1]) == "--compare")
        return compare(argc, argv);
    if (argc == 7 && std::string(argv[1]) == "--capture" && std::string(argv[3]) == "--rig" &&
        std::string(argv[5]) == "--truth")
        return fitCapture(argv[2], argv[4], argv[6]);
    int seeds = 20;
    double gainPercent = 6, colourPercent = 4;
    std::string rigName = "bsp/rigs/ring8-imx219.json";
    int divisor = 8;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string option = argv[i];
        if (option == "--seeds")
            seeds = std::atoi(argv[i + 1]);
        else if (option == "--gain-percent")
            gainPercent = std::atof(argv[i + 1]);
        else if (option == "--colour-percent")
            colourPercent = std::atof(argv[i + 1]);
        else if (option == "--rig")
            rigName = argv[i + 1];
        else if (option == "--divisor")
            divisor = std::max(1, std::atoi(argv[i + 1]));
        else {
            std::fprintf(stderr, "usage: photometric_sweep [--seeds N] [--gain-percent G] [--colour-percent C] "
                                 "[--rig RIG] [--divisor D]\n");
            return 2;
        }
    }
    auto shipped = loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / rigName, RigFormat::camhead);
    if (!shipped) {
        std::fprintf(stderr, "%s\n", shipped.error().message().c_str());
        return 1;
    }
    const Rig nominal = shipped->downscaled(divisor);
    std::printf("%s at 1/%d (%dx%d), gain +-%g %%, colour +-%g %%, noise sigma 1.5 codes\n", shipped->name.c_str(),
                divisor, nominal.cameras[0].width, nominal.cameras[0].height, gainPercent, colourPercent);
    std::printf("seed  before %%  truth-geometry %%  mismatch %% before->after  nominal-geometry %%  mismatch %%\n");
    std::vector<double> before, afterTruth, afterNominal, afterVignetting;
    for (int seed = 1; seed <= seeds; ++seed) {
        PerturbOptions options;
        options.seed = std::uint64_t(seed);
        options.gainFraction = gainPercent / 100;
        options.colourFraction = colourPercent / 100;
        auto truth = perturbRig(nominal, options);
        if (!truth) {
            std::fprintf(stderr, "%s\n", truth.error().message().c_str());
            return 1;
        }
        const auto capture = test::renderPhotometric(truth->truth, std::uint64_t(seed));
        const auto expected = test::gaugedSensitivity(truth->truth);
        const Rig known = plainPhotometry(truth->truth);
        auto a = fitPhotometry(known, capture.frames);
        auto b = fitPhotometry(nominal, capture.frames);
        Rig wrongVignetting = known; // the truth geometry with the nominal vignetting
        for (std::size_t i = 0; i < wrongVignetting.cameras.size(); ++i)
            wrongVignetting.cameras[i].vignetting = nominal.cameras[i].vignetting;
        auto v = fitPhotometry(wrongVignetting, capture.frames);
        if (!a || !b || !v) {
            std::fprintf(stderr, "seed %d: %s\n", seed, (!a ? a : !b ? b : v).error().message().c_str());
            return 1;
        }
        afterVignetting.push_back(test::worstSensitivityError(sensitivity(*v), expected));
        before.push_back(test::worstSensitivityError(test::gaugedSensitivity(known), expected));
        afterTruth.push_back(test::worstSensitivityError(sensitivity(*a), expected));
        afterNominal.push_back(test::worstSensitivityError(sensitivity(*b), expected));
        std::printf("%4d  %7.3f   %7.3f           %6.2f -> %5.2f        %7.3f             %6.2f -> %5.2f\n", seed,
                    100 * before.back(), 100 * afterTruth.back(), a->mismatchBeforePercent, a->mismatchAfterPercent,
                    100 * afterNominal.back(), b->mismatchBeforePercent, b->mismatchAfterPercent);
    }
    std::printf("worst per-channel sensitivity error over the %zu cameras, %d seeds:\n", nominal.cameras.size(), seeds);
    summary("before (gains 1)", before);
    summary("after, truth geometry", afterTruth);
    summary("after, nominal geometry", afterNominal);
    summary("after, nominal vignetting", afterVignetting);
    return 0;
}
