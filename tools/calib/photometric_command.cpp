// camhead-calib photometric: calib::fitPhotometry on a raw capture, the rig written back with
// each camera's gain and colour.
#include "photometric_command.hpp"

#include "cli.hpp"
#include "raw_frames.hpp"

#include "camhead/base/file_io.hpp"
#include "camhead/calib/photometric_fit.hpp"
#include "camhead/calib/rig_import.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace camhead::calibcli {

const char* const kPhotometricUsage = R"(  camhead-calib photometric --rig RIG --frames DIR/frame-NNNNNN --out RIG [--report FILE.json]
    Each camera's gain and colour (white balance) matched across the overlaps of one capture of
    any scene (camheadd --output raw:DIR): directions seen by two cameras are compared after the
    rig's vignetting correction, and per channel the log sensitivities are solved by least
    squares over all pairs; the fitted cameras keep RIG's mean log sensitivity (the overlaps
    give the cameras relative to each other, not an absolute level or white point). All or
    none of frame.json's cameras must give exposure_us and gain. RIG's geometry
    should be calibrated first (camhead-calib rig): misregistered overlaps bias the match.
    Codes are taken as linear. Writes RIG with each fitted camera's "gain" and "colour";
    the LUT built from it folds the gain into the contribution gains (the colour has no
    register in the datapath). --report writes the per-camera figures as JSON.
)";

namespace {

nlohmann::json reportJson(const calib::PhotometricFit& fit, const std::string& out, bool exposures)
{
    nlohmann::json cameras = nlohmann::json::array();
    for (std::size_t i = 0; i < fit.cameras.size(); ++i) {
        const auto& c = fit.cameras[i];
        cameras.push_back({{"slot", i},
                           {"id", c.id},
                           {"fitted", c.fitted},
                           {"gain", c.gain},
                           {"colour", c.colour},
                           {"samples", c.samples},
                           {"mismatch_before_percent", c.mismatchBeforePercent},
                           {"mismatch_after_percent", c.mismatchAfterPercent}});
    }
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& p : fit.pairs)
        pairs.push_back({{"cameras", {p.a, p.b}}, {"samples", p.samples}});
    return {{"ok", true},
            {"command", "photometric"},
            {"out", out},
            {"gauge", "the fitted cameras keep the input rig's mean log sensitivity per channel"},
            {"exposures_used", exposures},
            {"samples", fit.samples},
            {"outliers", fit.outliers},
            {"mismatch_before_percent", fit.mismatchBeforePercent},
            {"mismatch_after_percent", fit.mismatchAfterPercent},
            {"pairs", pairs},
            {"cameras", cameras}};
}

} // namespace

int photometricCommand(int argc, char** argv)
{
    std::string rigFile, framesDir, out, reportFile;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            std::cout << kPhotometricUsage;
            return kExitOk;
        }
        if (arg == "--rig")
            rigFile = optionValue(argc, argv, i);
        else if (arg == "--frames")
            framesDir = optionValue(argc, argv, i);
        else if (arg == "--out")
            out = optionValue(argc, argv, i);
        else if (arg == "--report")
            reportFile = optionValue(argc, argv, i);
        else
            throw UsageError{"unexpected argument " + arg};
    }
    if (rigFile.empty() || framesDir.empty() || out.empty())
        throw UsageError{"--rig, --frames and --out are required"};
    // Neither output may replace what this run reads, nor the other.
    refuseOutInside(out, framesDir, "--frames");
    if (!reportFile.empty()) {
        refuseOutInside(reportFile, framesDir, "--frames");
        if (samePath(reportFile, out))
            throw UsageError{"--report and --out name the same file"};
    }
    auto rig = calib::loadRig(rigFile, calib::RigFormat::camhead);
    if (!rig)
        return failWith(rig.error().describe(), kExitUsage);
    auto raw = loadRawFrames(framesDir, rig->cameras.size());
    if (!raw)
        return failWith(raw.error().describe(), rawFramesExitStatus(raw.error()));
    // Cameras exposed apart are compared per unit of exposure x gain, when frame.json says it
    // for every camera; otherwise they are taken as exposed alike.
    // Some cameras with an exposure and others without is a broken capture: taken as equal,
    // an HDR pair's exposure ratio would be fitted as sensor gain.
    std::size_t withExposure = 0;
    for (const auto& f : raw->cameras)
        withExposure += f.exposureUs > 0 && f.gain > 0 ? 1 : 0;
    if (withExposure > 0 && withExposure < raw->cameras.size())
        return failWith(framesDir + "/frame.json: " + std::to_string(withExposure) + " of " +
                            std::to_string(raw->cameras.size()) +
                            " cameras give a positive exposure_us and gain; all or none must",
                        kExitUsage);
    const bool exposures = withExposure > 0;
    std::vector<calib::PhotometricFrame> frames(rig->cameras.size());
    for (const auto& f : raw->cameras) {
        auto& frame = frames[f.slot];
        frame.width = f.width;
        frame.height = f.height;
        frame.rgb = f.rgb;
        frame.black = raw->black;
        frame.white = raw->white;
        frame.exposure = exposures ? f.exposureUs * f.gain : 1;
    }
    auto fit = calib::fitPhotometry(*rig, frames);
    if (!fit)
        return failWith(fit.error().describe(),
                        fit.error().code() == Errc::invalid_argument ? kExitUsage : kExitFailure);
    // A fit the rig format cannot hold (a camera 20x darker than the rest) is a failure, not
    // a file no later command can load.
    const calib::Rig fitted = calib::applyPhotometry(*rig, *fit);
    if (auto valid = fitted.validate(); !valid)
        return failWith("the fit leaves the rig invalid, not written: " + valid.error().message(), kExitFailure);
    if (auto written = writeFileAtomic(out, calib::formatCamheadRig(fitted)); !written)
        return failWith(written.error().describe(), kExitFailure);
    const auto report = reportJson(*fit, out, exposures);
    if (!reportFile.empty())
        if (auto written = writeFileAtomic(reportFile, dumpJson(report) + "\n"); !written)
            return failWith(written.error().describe(), kExitFailure);
    if (jsonOutput) {
        std::cout << dumpJson(report) << "\n";
        return kExitOk;
    }
    std::printf("camhead-calib: photometric fit of %zu camera(s) from %s: %zu samples in %zu overlap pairs "
                "(%zu outliers), mismatch %.2f %% -> %.2f %%%s\n"
                "  camera   samples  gain     colour r  g        b        mismatch before -> after (%%)\n",
                raw->cameras.size(), framesDir.c_str(), fit->samples, fit->pairs.size(), fit->outliers,
                fit->mismatchBeforePercent, fit->mismatchAfterPercent,
                exposures ? "" : " (frame.json gives no exposures: the cameras are taken as exposed alike)");
    for (const auto& c : fit->cameras) {
        if (!c.fitted) {
            std::printf("  %-7s  not fitted (no frame, or no overlap with the others)\n", c.id.c_str());
            continue;
        }
        std::printf("  %-7s %8zu  %.4f   %.4f   %.4f   %.4f   %6.2f -> %5.2f\n", c.id.c_str(), c.samples, c.gain,
                    c.colour[0], c.colour[1], c.colour[2], c.mismatchBeforePercent, c.mismatchAfterPercent);
    }
    std::printf("camhead-calib: wrote %s%s%s\n", out.c_str(), reportFile.empty() ? "" : " and ",
                reportFile.c_str());
    return kExitOk;
}

} // namespace camhead::calibcli
