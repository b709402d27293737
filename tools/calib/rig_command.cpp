// camhead-calib rig: reads one or more raw captures (camheadd --output raw:DIR), matches features
// across the nominal rig's overlaps and adjusts the rig (camhead/calib/rig_calibration.hpp), writes
// the calibrated rig and a report.
#include "rig_command.hpp"

#include "cli.hpp"
#include "raw_frames.hpp"

#include "camhead/calib/rig_calibration.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/base/file_io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace camhead::calibcli {

const char* const kRigUsage = R"(  camhead-calib rig --nominal RIG --frames DIR/frame-NNNNNN [--frames ...] --out RIG
                    [--report FILE.json] [--refine rotation,focal,principal,distortion]
                    [--min-matches N] [--hold-unmatched]
    Geometric calibration from the head's own frames of any textured scene (no target): each
    --frames is one frame directory that camheadd --output raw:DIR wrote. SIFT features are
    matched between the cameras whose fields of view overlap under RIG (ratio test, within 3
    degrees of the nominal geometry, RANSAC on the pair's rotation), then a bundle adjustment
    (Huber loss) moves, per camera, what --refine lists (default rotation,focal): the rotation,
    fx and fy by one scale, the principal point (held at RIG's when the overlaps do not determine
    it to 0.5 px), the distortion coefficients (focal and distortion under a weak prior
    towards RIG's: 2 %, 0.01). Several --frames may show the head in different poses (tipped
    on its side: cameras that saw only sky see texture); the poses need not be known. Scene points are directions at infinity (a scene
    metres away): positions are kept. The overlaps cannot see a turn of the whole rig: the mean
    rotation correction is held at zero (the rig keeps RIG's average orientation). A pair with
    fewer than N (12) matches is not used; a camera left without a used pair is a failure, or
    with --hold-unmatched keeps RIG's parameters (reported). Writes RIG with the refined parameters (everything else
    kept) and prints per camera the reprojection RMS, the correction and its standard deviation,
    the pairs used with their matches, and the seam error (RMS disagreement of the matched
    features between the two cameras, pixels and degrees) under RIG and the calibrated rig.
    Exit 1 when a camera has too few matches (named) or this build has no OpenCV.
)";

namespace {

calib::RefineSet refineList(const std::string& text)
{
    calib::RefineSet r{false, false, false, false};
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        if (item == "rotation")
            r.rotation = true;
        else if (item == "focal")
            r.focal = true;
        else if (item == "principal")
            r.principal = true;
        else if (item == "distortion")
            r.distortion = true;
        else
            throw UsageError{"--refine: " + item + " is not rotation, focal, principal or distortion"};
    }
    if (!r.rotation && !r.focal && !r.principal && !r.distortion)
        throw UsageError{"--refine lists nothing"};
    return r;
}

nlohmann::json seamJson(const calib::SeamError& e)
{
    return {{"rms_px", e.rmsPx}, {"rms_deg", e.rmsDeg}, {"features", e.features}};
}

} // namespace

int rigCommand(int argc, char** argv)
{
    std::string nominalFile, out, reportFile;
    std::vector<std::string> framesDirs;
    calib::CalibrationOptions options;
    std::string refineText = "rotation,focal";
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            std::cout << "usage:\n" << kRigUsage;
            return kExitOk;
        }
        if (arg == "--nominal")
            nominalFile = optionValue(argc, argv, i);
        else if (arg == "--frames")
            framesDirs.push_back(optionValue(argc, argv, i));
        else if (arg == "--out")
            out = optionValue(argc, argv, i);
        else if (arg == "--report")
            reportFile = optionValue(argc, argv, i);
        else if (arg == "--refine")
            refineText = optionValue(argc, argv, i);
        else if (arg == "--hold-unmatched")
            options.holdUnmatched = true;
        else if (arg == "--min-matches")
            options.minMatchesPerPair = std::size_t(wholeNumber(arg, optionValue(argc, argv, i), 3, 1000000));
        else
            throw UsageError{"unexpected argument " + arg};
    }
    if (nominalFile.empty() || framesDirs.empty() || out.empty())
        throw UsageError{"--nominal, --frames and --out are required"};
    options.refine = refineList(refineText);
    if (!reportFile.empty() && samePath(reportFile, out))
        throw UsageError{"--report and --out name the same file"};
    // The same capture twice would count its matches twice (and halve the reported spread).
    for (std::size_t i = 0; i < framesDirs.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            if (samePath(framesDirs[i], framesDirs[j]))
                throw UsageError{"--frames " + framesDirs[i] + " is given twice"};
    for (const auto& dir : framesDirs) {
        refuseOutInside(out, dir, "--frames");
        if (!reportFile.empty())
            refuseOutInside(reportFile, dir, "--frames");
    }
    auto nominal = calib::loadRig(nominalFile, calib::RigFormat::camhead);
    if (!nominal)
        return failWith(nominal.error().describe(), kExitUsage);
    if (!calib::featureMatchingAvailable())
        return failWith("rig: this camhead-calib was built without OpenCV (features2d): no feature matching; "
                        "calibrate on a host build",
                        kExitFailure);
    const auto pairs = calib::overlappingPairs(*nominal);
    std::vector<calib::RigCapture> captures;
    for (const auto& dir : framesDirs) {
        auto frames = loadRawFrames(dir, nominal->cameras.size());
        if (!frames)
            return failWith(frames.error().describe(), rawFramesExitStatus(frames.error()));
        captures.push_back(greyCapture(*frames, nominal->cameras.size()));
    }
    auto matches = calib::matchFeatures(*nominal, captures, pairs);
    if (!matches)
        return failWith(matches.error().describe(),
                        matches.error().code() == Errc::invalid_argument ? kExitUsage : kExitFailure);
    auto result = calib::calibrateRig(*nominal, *matches, options);
    if (!result)
        return failWith(result.error().describe(),
                        result.error().code() == Errc::invalid_argument ? kExitUsage : kExitFailure);

    // --hold-unmatched on a capture without texture (a black scene) would write the nominal rig as
    // calibrated: at least one pair must have been used.
    if (std::none_of(result->pairs.begin(), result->pairs.end(), [](const auto& p) { return p.used; }))
        return failWith("rig: no overlap pair had enough matches (--min-matches " +
                            std::to_string(options.minMatchesPerPair) + "): nothing was calibrated, " + out +
                            " not written",
                        kExitFailure);
    nlohmann::json cameras = nlohmann::json::array();
    for (std::size_t c = 0; c < result->cameras.size(); ++c) {
        const auto& cc = result->cameras[c];
        cameras.push_back({{"slot", c},
                           {"id", cc.id},
                           {"observations", cc.observations},
                           {"rms_px", cc.rmsPx},
                           {"rotation_deg", cc.rotationDeg},
                           {"focal_percent", cc.focalPercent},
                           {"principal_px", {cc.principalPx.x(), cc.principalPx.y()}},
                           {"sigma_rotation_deg", cc.sigmaRotationDeg},
                           {"sigma_focal_percent", cc.sigmaFocalPercent},
                           {"sigma_principal_px", cc.sigmaPrincipalPx},
                           {"principal_held", cc.principalHeld},
                           {"unmatched", cc.unmatched}});
    }
    nlohmann::json pairJson = nlohmann::json::array();
    for (const auto& p : result->pairs)
        pairJson.push_back({{"a", nominal->cameras[p.pair.a].id},
                            {"b", nominal->cameras[p.pair.b].id},
                            {"overlap", p.pair.fraction},
                            {"matches", p.matches},
                            {"used", p.used},
                            {"seam_nominal", seamJson(p.nominal)},
                            {"seam_calibrated", seamJson(p.calibrated)}});
    const nlohmann::json report = {{"ok", true},
                                   {"command", "rig"},
                                   {"nominal", nominalFile},
                                   {"frames", framesDirs},
                                   {"out", out},
                                   {"refine", refineText},
                                   {"gauge", "mean rotation correction 0"},
                                   {"iterations", result->iterations},
                                   {"residual_sigma_px", result->residualSigmaPx},
                                   {"seam_nominal", seamJson(result->seamNominal)},
                                   {"seam_calibrated", seamJson(result->seamCalibrated)},
                                   {"cameras", cameras},
                                   {"pairs", pairJson}};
    if (auto written = writeFileAtomic(out, calib::formatCamheadRig(result->rig)); !written)
        return failWith(written.error().describe(), kExitFailure);
    if (!reportFile.empty())
        if (auto written = writeFileAtomic(reportFile, report.dump(2) + "\n"); !written)
            return failWith(written.error().describe(), kExitFailure);
    if (jsonOutput) {
        std::cout << dumpJson(report) << "\n";
        return kExitOk;
    }
    std::printf("camhead-calib: rig calibration of %zu cameras from %zu capture(s), refine %s\n",
                nominal->cameras.size(), captures.size(), refineText.c_str());
    std::printf("  pairs (matches, seam nominal -> calibrated):\n");
    for (const auto& p : result->pairs)
        std::printf("    %-8s %-8s %6zu  %s\n", nominal->cameras[p.pair.a].id.c_str(), nominal->cameras[p.pair.b].id.c_str(),
                    p.matches,
                    p.used ? (std::to_string(p.nominal.rmsPx).substr(0, 6) + " -> " +
                              std::to_string(p.calibrated.rmsPx).substr(0, 6) + " px")
                                 .c_str()
                           : "not used (too few)");
    std::printf("  camera   observations  rms (px)  rotation (deg)     focal (%%)          principal (px)\n");
    for (const auto& cc : result->cameras)
        std::printf("  %-8s %12zu  %8.3f  %6.3f +-%6.3f  %+7.3f +-%6.3f  %+6.2f %+6.2f +-%5.2f%s\n", cc.id.c_str(),
                    cc.observations, cc.rmsPx, cc.rotationDeg, cc.sigmaRotationDeg, cc.focalPercent,
                    cc.sigmaFocalPercent, cc.principalPx.x(), cc.principalPx.y(), cc.sigmaPrincipalPx,
                    cc.unmatched ? " (no matches: kept)" : cc.principalHeld ? " (principal held: not determined)" : "");
    std::printf("  seam error: nominal %.3f px (%.4f deg), calibrated %.3f px (%.4f deg), %zu features\n",
                result->seamNominal.rmsPx, result->seamNominal.rmsDeg, result->seamCalibrated.rmsPx,
                result->seamCalibrated.rmsDeg, result->seamCalibrated.features);
    std::printf("camhead-calib: wrote %s\n", out.c_str());
    return kExitOk;
}

} // namespace camhead::calibcli
