// camhead-calib: camera response curves (Debevec-Malik) from exposure brackets, vignetting from
// flat-field frames of the head, and truth rigs for the emulator.
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/calib/vignetting_fit.hpp"
#include "camhead/exposure/response.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/image/image.hpp"
#include "camhead/pictures/exposure_charts.hpp"
#include "camhead/version.hpp"

#include "cli.hpp"
#include "raw_frames.hpp"
#include "intrinsics_command.hpp"
#include "photometric_command.hpp"
#include "rig_command.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <utility>
#include <string>
#include <vector>

namespace {

using namespace camhead;
using namespace camhead::calibcli;

const char* const kUsageHead = R"(usage:
  camhead-calib response --images A.png B.png ... --times T1 T2 ... --out response.json
                         [--lambda L] [--samples 2..100000] [--bits 8..12]
                         [--plot FILE.png]
    Debevec-Malik response recovery, per channel, hat weights, g(mid) = 0.
    --plot also writes the curve as a chart: ln exposure g(z) over the pixel value,
    one line per channel (R, G, B), with axes, units and a legend.
    --times are the exposure times of the images in any one unit.
    --bits 8 (default) reads 8-bit PNGs; 9..12 reads 16-bit PNGs holding codes below 2^bits.
  camhead-calib perturb --nominal RIG --out RIG [--seed N] [--rotation-deg D] [--position-mm MM]
                        [--focal-percent P] [--principal-px PX] [--distortion D] [--vignetting V]
                        [--gain-percent G] [--colour-percent C]
    A truth rig for the emulator (camheadd --emu-truth-rig): every camera of the nominal
    rig turned by exactly D degrees (default 0.5) about a random axis, moved by up to MM
    (2), fx and fy scaled by up to +-P % (1), cx and cy moved by up to PX pixels (2), each
    distortion coefficient by up to D (0.002), each vignetting coefficient by up to V (0.05),
    the camera's gain by up to +-G % and each colour gain by up to +-C % (both 0: off);
    the same seed (default 1) gives the same draws on every machine. Prints what changed.
  camhead-calib vignetting --rig RIG --frames DIR --out RIG
    Each camera's vignetting (falloff 1 + a r^2 + b r^4 + c r^6) fitted to a flat field: DIR is
    one frame-NNNNNN directory that camheadd --output raw:DIR wrote while the head looked at a
    uniformly lit scene (an evenly lit white dome, or on an emulated board --scene of a flat
    grey map). Writes RIG with the fitted coefficients (everything else kept) and prints, per
    camera, the pixels used, the residual and how far the falloff moved from RIG's.
)";
const char* const kUsageTail = R"(  camhead-calib --version [--json]
  --json (anywhere)  the result is one JSON object on stdout ({"ok":true,...}); a failure
                     is {"ok":false,"error":"..."} on stdout with the same exit status
exit status: 0 ok, 1 failure, 2 usage
)";

std::string usage() { return std::string(kUsageHead) + kPhotometricUsage + kRigUsage + kIntrinsicsUsage + kUsageTail; }

Result<exposure::BracketImage> readImage(const std::string& file, int bits, double time)
{
    exposure::BracketImage im;
    im.exposure = time;
    if (bits == 8) {
        auto png = image::readPng8(file);
        if (!png)
            return fail(png.error());
        im.width = png->width;
        im.height = png->height;
        im.channels = png->channels;
        im.codes.assign(png->samples.begin(), png->samples.end());
        return im;
    }
    auto png = image::readPng16(file);
    if (!png)
        return fail(png.error());
    im.width = png->width;
    im.height = png->height;
    im.channels = png->channels;
    im.codes = std::move(png->samples);
    for (auto c : im.codes)
        if (c >> bits)
            return fail(Errc::invalid_argument, file + ": code " + std::to_string(c) +
                                                    " does not fit --bits " + std::to_string(bits));
    return im;
}

int response(int argc, char** argv)
{
    std::vector<std::string> images, times;
    std::string out, plot;
    exposure::ResponseOptions options;
    int bits = 8;
    std::vector<std::string>* list = nullptr;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&] { return optionValue(argc, argv, i); };
        if (arg == "--images") {
            list = &images;
        } else if (arg == "--times") {
            list = &times;
        } else if (arg == "--out") {
            out = value(), list = nullptr;
        } else if (arg == "--plot") {
            plot = value(), list = nullptr;
        } else if (arg == "--lambda") {
            options.lambda = number(arg, value()), list = nullptr;
        } else if (arg == "--samples") {
            options.samples = int(wholeNumber(arg, value(), 2, exposure::kMaxResponseSamples)),
            list = nullptr;
        } else if (arg == "--bits") {
            const double b = number(arg, value());
            if (b != std::floor(b) || b < 8 || b > 12)
                throw UsageError{"--bits: " + std::string(argv[i]) + " is not 8..12"};
            bits = int(b), list = nullptr;
        } else if (arg.rfind("--", 0) == 0 || !list) {
            throw UsageError{"unexpected argument " + arg};
        } else {
            list->push_back(arg);
        }
    }
    if (images.empty() || out.empty())
        throw UsageError{"--images and --out are required"};
    if (times.size() != images.size())
        throw UsageError{"--times: " + std::to_string(times.size()) + " times for " +
                         std::to_string(images.size()) + " images"};
    options.levels = 1 << bits;
    std::vector<exposure::BracketImage> bracket;
    for (std::size_t i = 0; i < images.size(); ++i) {
        const double t = number("--times", times[i]);
        if (t <= 0)
            throw UsageError{"--times: " + times[i] + " (for " + images[i] + ") is not positive"};
        auto im = readImage(images[i], bits, t);
        if (!im)
            return failWith(im.error().describe(), kExitFailure);
        bracket.push_back(std::move(*im));
    }
    auto curve = exposure::recoverResponse(bracket, options);
    if (!curve)
        return failWith(curve.error().describe(), kExitFailure);
    if (auto written = writeFileAtomic(out, exposure::formatResponseJson(*curve)); !written)
        return failWith(written.error().describe(), kExitFailure);
    if (!plot.empty())
        if (auto drawn = image::writePng(plot, pictures::responseChart(*curve)); !drawn)
            return failWith(drawn.error().describe(), kExitFailure);
    if (jsonOutput) {
        nlohmann::json result{{"ok", true},
                              {"command", "response"},
                              {"out", out},
                              {"channels", curve->g.size()},
                              {"levels", curve->levels},
                              {"lambda", curve->lambda},
                              {"images", bracket.size()}};
        if (!plot.empty())
            result["plot"] = plot;
        std::cout << dumpJson(result) << "\n";
        return kExitOk;
    }
    std::cout << "camhead-calib: response of " << curve->g.size() << " channel(s), "
              << curve->levels << " levels, lambda " << curve->lambda << " from "
              << bracket.size() << " images -> " << out << (plot.empty() ? "" : ", plot " + plot)
              << "\n";
    return kExitOk;
}

int perturb(int argc, char** argv)
{
    std::string nominalFile, out;
    calib::PerturbOptions options;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&] { return optionValue(argc, argv, i); };
        auto amount = [&](double max) {
            const double v = number(arg, value());
            if (v < 0 || v > max)
                throw UsageError{arg + ": " + std::string(argv[i]) + " is outside 0.." + std::to_string(max)};
            return v;
        };
        if (arg == "--help" || arg == "-h") {
            std::cout << usage();
            return kExitOk;
        }
        if (arg == "--nominal")
            nominalFile = value();
        else if (arg == "--out")
            out = value();
        else if (arg == "--seed")
            options.seed = std::uint64_t(wholeNumber(arg, value(), 0, 999999999999999999ll));
        else if (arg == "--rotation-deg")
            options.rotationDeg = amount(45);
        else if (arg == "--position-mm")
            options.positionMm = amount(1000);
        else if (arg == "--focal-percent")
            options.focalFraction = amount(49) / 100;
        else if (arg == "--principal-px")
            options.principalPx = amount(1000);
        else if (arg == "--distortion")
            options.distortion = amount(1);
        else if (arg == "--vignetting")
            options.vignetting = amount(1);
        else if (arg == "--gain-percent")
            options.gainFraction = amount(49) / 100;
        else if (arg == "--colour-percent")
            options.colourFraction = amount(49) / 100;
        else
            throw UsageError{"unexpected argument " + arg};
    }
    if (nominalFile.empty() || out.empty())
        throw UsageError{"--nominal and --out are required"};
    auto nominal = calib::loadRig(nominalFile, calib::RigFormat::camhead);
    if (!nominal)
        return failWith(nominal.error().describe(), kExitUsage);
    auto perturbed = calib::perturbRig(*nominal, options);
    if (!perturbed)
        return failWith(perturbed.error().describe(), kExitFailure);
    if (auto written = writeFileAtomic(out, calib::formatCamheadRig(perturbed->truth)); !written)
        return failWith(written.error().describe(), kExitFailure);
    if (jsonOutput) {
        nlohmann::json cameras = nlohmann::json::array();
        for (const auto& c : perturbed->changes)
            cameras.push_back({{"id", c.id},
                               {"rotation_deg", c.rotationDeg},
                               {"rotation_axis", {c.axis.x(), c.axis.y(), c.axis.z()}},
                               {"position_mm", c.positionMm},
                               {"focal_percent", c.focalFraction * 100},
                               {"principal_px", {c.principalPx.x(), c.principalPx.y()}}});
        std::cout << dumpJson({{"ok", true}, {"command", "perturb"}, {"out", out}, {"seed", options.seed},
                               {"cameras", cameras}})
                  << "\n";
        return kExitOk;
    }
    std::printf("camhead-calib: truth rig %s (seed %llu) -> %s\n", perturbed->truth.name.c_str(),
                static_cast<unsigned long long>(options.seed), out.c_str());
    std::printf("  camera  rotation (deg)  about axis (world x y z)   moved (mm)  focal (%%)  principal point (px)\n");
    for (const auto& c : perturbed->changes)
        std::printf("  %-7s %14.3f  %+6.3f %+6.3f %+6.3f        %10.3f  %+9.3f  %+7.3f %+7.3f\n", c.id.c_str(),
                    c.rotationDeg, c.axis.x(), c.axis.y(), c.axis.z(), c.positionMm, c.focalFraction * 100,
                    c.principalPx.x(), c.principalPx.y());
    return kExitOk;
}

// The largest change of the falloff between two coefficient sets over a camera's sensor, in %.
double falloffChangePercent(const calib::Camera& camera, const std::array<double, 3>& other)
{
    calib::Camera moved = camera;
    moved.vignetting = other;
    double worst = 0;
    for (int y = 0; y < camera.height; y += 8)
        for (int x = 0; x < camera.width; x += 8) {
            const Eigen::Vector2d pixel(x, y);
            worst = std::max(worst, std::abs(camera.vignettingGain(pixel) / moved.vignettingGain(pixel) - 1));
        }
    return 100 * worst;
}

// Bit depth and colour type from a PNG's IHDR (the first chunk, by the PNG specification).
int vignetting(int argc, char** argv)
{
    std::string rigFile, framesDir, out;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            std::cout << usage();
            return kExitOk;
        }
        if (arg == "--rig")
            rigFile = optionValue(argc, argv, i);
        else if (arg == "--frames")
            framesDir = optionValue(argc, argv, i);
        else if (arg == "--out")
            out = optionValue(argc, argv, i);
        else
            throw UsageError{"unexpected argument " + arg};
    }
    if (rigFile.empty() || framesDir.empty() || out.empty())
        throw UsageError{"--rig, --frames and --out are required"};
    auto rig = calib::loadRig(rigFile, calib::RigFormat::camhead);
    if (!rig)
        return failWith(rig.error().describe(), kExitUsage);
    // --out must not replace what this run reads: the frames or (by another name) nothing else.
    refuseOutInside(out, framesDir, "--frames");
    auto frames = loadRawFrames(framesDir, rig->cameras.size());
    if (!frames)
        return failWith(frames.error().describe(), rawFramesExitStatus(frames.error()));
    calib::Rig fitted = *rig;
    nlohmann::json report = nlohmann::json::array();
    if (!jsonOutput)
        std::printf("camhead-calib: vignetting of %zu camera(s) from %s\n"
                    "  camera   pixels  level (codes)  a        b        c        residual (%%)  falloff moved (%%)\n",
                    frames->cameras.size(), framesDir.c_str());
    for (const auto& frame : frames->cameras) {
        calib::Camera& camera = fitted.cameras[frame.slot];
        auto fit = calib::fitVignetting(camera, {frame.width, frame.height, frame.rgb, frames->black, frames->white});
        if (!fit)
            return failWith(fit.error().describe(), kExitFailure);
        const double moved = falloffChangePercent(camera, fit->coefficients);
        camera.vignetting = fit->coefficients;
        report.push_back({{"slot", frame.slot}, {"id", camera.id}, {"pixels", fit->samples}, {"level", fit->level},
                          {"vignetting", fit->coefficients}, {"residual_percent", fit->rmsPercent},
                          {"falloff_moved_percent", moved}});
        if (!jsonOutput)
            std::printf("  %-7s %7zu  %13.1f  %+.4f  %+.4f  %+.4f  %12.3f  %17.2f\n", camera.id.c_str(), fit->samples,
                        fit->level, fit->coefficients[0], fit->coefficients[1], fit->coefficients[2],
                        fit->rmsPercent, moved);
    }
    if (auto written = writeFileAtomic(out, calib::formatCamheadRig(fitted)); !written)
        return failWith(written.error().describe(), kExitFailure);
    if (jsonOutput)
        std::cout << dumpJson({{"ok", true}, {"command", "vignetting"}, {"out", out}, {"cameras", report}}) << "\n";
    else
        std::printf("camhead-calib: wrote %s\n", out.c_str());
    return kExitOk;
}

} // namespace

int main(int argc, char** argv)
{
    // --json is global: taken out wherever it stands, before the command is read.
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i) {
        if (i > 0 && std::string(argv[i]) == "--json")
            jsonOutput = true;
        else
            args.push_back(argv[i]);
    }
    const int count = static_cast<int>(args.size());
    try {
        const std::string command = count > 1 ? args[1] : "";
        if (command == "response")
            return response(count, args.data());
        if (command == "perturb")
            return perturb(count, args.data());
        if (command == "vignetting")
            return vignetting(count, args.data());
        if (command == "photometric")
            return photometricCommand(count, args.data());
        if (command == "rig")
            return rigCommand(count, args.data());
        if (command == "intrinsics")
            return intrinsicsCommand(count, args.data());
        if (command == "--version") {
            if (count > 2)
                throw UsageError{"--version takes no arguments"};
            if (jsonOutput)
                std::cout << dumpJson(versionJson("camhead-calib")) << "\n";
            else
                std::cout << versionText("camhead-calib");
            return kExitOk;
        }
        if (command == "--help" || command == "-h") {
            std::cout << usage();
            return kExitOk;
        }
        throw UsageError{command.empty() ? "no command" : "unknown command " + command};
    } catch (const UsageError& e) {
        if (jsonOutput)
            return failWith(e.message, kExitUsage);
        std::cerr << "camhead-calib: " << e.message << "\n" << usage();
        return kExitUsage;
    }
}
