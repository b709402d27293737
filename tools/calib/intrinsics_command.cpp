// camhead-calib intrinsics: finds a chessboard in each view (image files of one camera, or raw
// captures of the head: every camera's frame), fits each camera's lens with OpenCV
// (camhead/calib/target_calibration.hpp) and writes the rig with the fitted intrinsics.
#include "intrinsics_command.hpp"

#include "cli.hpp"
#include "raw_frames.hpp"

#include "camhead/base/file_io.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/target_calibration.hpp"
#include "camhead/image/image.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace camhead::calibcli {

const char* const kIntrinsicsUsage =
    R"(  camhead-calib intrinsics --rig RIG --board COLSxROWS[:SQUARE_MM] --out RIG
                           (--images FILE... [--camera ID] | --frames DIR/frame-NNNNNN [--frames ...])
                           [--fit-k3] [--square-pixels] [--report FILE.json]
    Each camera's lens (fx, fy, cx, cy, distortion) from views of a chessboard of COLS x ROWS
    inner corners (OpenCV's pattern size; squares SQUARE_MM apart, default 25: it scales the
    board's poses only). --images: photos (PNG or JPEG) of one camera (--camera names it; not
    needed for a rig of one camera). --frames: raw captures (camheadd --output raw:DIR), each
    camera's frame a view; cameras that found the whole board in fewer than 3 views keep RIG's
    lens (reported). The fit is OpenCV's (calibrateCamera for pinhole, fisheye::calibrate for
    fisheye; ftheta is refused) started from RIG's lens; k3 is held unless --fit-k3 (a board
    that does not reach the corners trades k2 against k3); --square-pixels holds fx/fy (pinhole).
    Cover the whole image, corners included, with the board over the views.
    Pose, field of view, vignetting and gain are kept: calibrate the rotations after it
    (camhead-calib rig --refine rotation). Prints per camera the views used, the reprojection
    RMS, the lens before and after and the standard deviations OpenCV gives.
    Exit 1 when no camera could be calibrated or this build has no OpenCV.
)";

namespace {

calib::ChessboardSpec boardSpec(const std::string& text)
{
    calib::ChessboardSpec board;
    const auto x = text.find('x');
    const auto colon = text.find(':');
    if (x == std::string::npos || x == 0)
        throw UsageError{"--board takes COLSxROWS[:SQUARE_MM] (inner corners), not " + text};
    board.columns = int(wholeNumber("--board", text.substr(0, x), 3, 64));
    board.rows = int(wholeNumber("--board", text.substr(x + 1, colon == std::string::npos ? std::string::npos : colon - x - 1), 3, 64));
    if (colon != std::string::npos) {
        board.squareMm = number("--board", text.substr(colon + 1));
        if (board.squareMm <= 0 || board.squareMm > 10000)
            throw UsageError{"--board: the square size is a length in mm, 0 to 10000"};
    }
    return board;
}

// A photo as the detector's 8-bit grey: the mean of its channels in display (sRGB) encoding.
Result<calib::GreyImage> greyPhoto(const std::string& file)
{
    auto linear = image::readLinear(file);
    if (!linear)
        return fail(linear.error());
    calib::GreyImage g{linear->width, linear->height,
                       std::vector<std::uint8_t>(std::size_t(linear->width) * std::size_t(linear->height))};
    for (std::size_t i = 0; i < g.pixels.size(); ++i) {
        double sum = 0;
        for (int c = 0; c < linear->channels; ++c)
            sum += linear->samples[i * std::size_t(linear->channels) + std::size_t(c)];
        g.pixels[i] = std::uint8_t(std::lround(255 * image::linearToSrgb(float(sum / linear->channels))));
    }
    return g;
}

} // namespace

int intrinsicsCommand(int argc, char** argv)
{
    std::string rigFile, boardText, out, reportFile, cameraId;
    std::vector<std::string> images, framesDirs;
    calib::TargetOptions options;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            std::cout << kIntrinsicsUsage;
            return kExitOk;
        }
        if (arg == "--rig")
            rigFile = optionValue(argc, argv, i);
        else if (arg == "--board")
            boardText = optionValue(argc, argv, i);
        else if (arg == "--out")
            out = optionValue(argc, argv, i);
        else if (arg == "--report")
            reportFile = optionValue(argc, argv, i);
        else if (arg == "--camera")
            cameraId = optionValue(argc, argv, i);
        else if (arg == "--frames")
            framesDirs.push_back(optionValue(argc, argv, i));
        else if (arg == "--images") {
            images.push_back(optionValue(argc, argv, i));
            while (i + 1 < argc && argv[i + 1][0] != '-')
                images.push_back(argv[++i]);
        } else if (arg == "--fit-k3")
            options.fitK3 = true;
        else if (arg == "--square-pixels")
            options.squarePixels = true;
        else
            throw UsageError{"unexpected argument " + arg};
    }
    if (rigFile.empty() || boardText.empty() || out.empty())
        throw UsageError{"--rig, --board and --out are required"};
    if (images.empty() == framesDirs.empty())
        throw UsageError{"give either --images (one camera's photos) or --frames (raw captures)"};
    if (!cameraId.empty() && images.empty())
        throw UsageError{"--camera goes with --images (--frames holds every camera)"};
    const calib::ChessboardSpec board = boardSpec(boardText);
    if (!reportFile.empty() && (samePath(reportFile, out) || samePath(reportFile, rigFile)))
        throw UsageError{"--report names the --out or --rig file"};
    for (const auto& list : {images, framesDirs})
        for (std::size_t i = 0; i < list.size(); ++i) {
            for (std::size_t j = 0; j < i; ++j)
                if (samePath(list[i], list[j]))
                    throw UsageError{list[i] + " is given twice (its view would count twice)"};
            if (samePath(list[i], out) || (!reportFile.empty() && samePath(list[i], reportFile)))
                throw UsageError{"--out or --report would replace the input " + list[i]};
        }
    for (const auto& dir : framesDirs) {
        refuseOutInside(out, dir, "--frames");
        if (!reportFile.empty())
            refuseOutInside(reportFile, dir, "--frames");
    }
    auto rig = calib::loadRig(rigFile, calib::RigFormat::camhead);
    if (!rig)
        return failWith(rig.error().describe(), kExitUsage);
    std::size_t only = 0;
    if (!images.empty()) {
        if (cameraId.empty() && rig->cameras.size() != 1)
            throw UsageError{"--images: the rig has " + std::to_string(rig->cameras.size()) +
                             " cameras; --camera ID names the one the photos are of"};
        if (!cameraId.empty()) {
            only = rig->cameras.size();
            for (std::size_t c = 0; c < rig->cameras.size(); ++c)
                if (rig->cameras[c].id == cameraId)
                    only = c;
            if (only == rig->cameras.size())
                return failWith("--camera: the rig has no camera " + cameraId, kExitUsage);
        }
    }
    if (!images.empty() && rig->cameras[only].model == calib::LensModel::ftheta)
        return failWith("camera " + rig->cameras[only].id +
                            ": the ftheta lens has no OpenCV calibration model (pinhole or fisheye)",
                        kExitUsage);
    if (!calib::haveTargetCalibration())
        return failWith("intrinsics: this camhead-calib was built without OpenCV (calib3d); calibrate on a host build",
                        kExitFailure);

    // Each camera's views: the image files, or its frame of each capture.
    std::vector<std::vector<calib::GreyImage>> views(rig->cameras.size());
    std::vector<std::string> viewNames;
    if (!images.empty()) {
        for (const auto& file : images) {
            auto grey = greyPhoto(file);
            if (!grey)
                return failWith(file + ": " + grey.error().describe(),
                                grey.error().code() == Errc::not_found ? kExitUsage : kExitFailure);
            // Checked as each photo is read, not after all of them are held.
            const calib::Camera& camera = rig->cameras[only];
            if (grey->width != camera.width || grey->height != camera.height)
                return failWith(file + " is " + std::to_string(grey->width) + "x" + std::to_string(grey->height) +
                                    ", the rig's camera " + camera.id + " " + std::to_string(camera.width) + "x" +
                                    std::to_string(camera.height),
                                kExitUsage);
            views[only].push_back(std::move(*grey));
        }
        viewNames = images;
    } else {
        for (const auto& dir : framesDirs) {
            auto frames = loadRawFrames(dir, rig->cameras.size());
            if (!frames)
                return failWith(frames.error().describe(), rawFramesExitStatus(frames.error()));
            auto capture = greyCapture(*frames, rig->cameras.size());
            for (std::size_t c = 0; c < capture.size(); ++c)
                if (!capture[c].pixels.empty())
                    views[c].push_back(std::move(capture[c]));
        }
        viewNames = framesDirs;
    }

    calib::Rig fitted = *rig;
    nlohmann::json cameras = nlohmann::json::array();
    std::size_t calibrated = 0;
    if (!jsonOutput)
        std::printf("camhead-calib: intrinsics from a %dx%d chessboard (%.1f mm squares), %zu view(s)\n"
                    "  camera   views  rms (px)  fx (px)             fy (px)             cx (px)            cy (px)\n",
                    board.columns, board.rows, board.squareMm, viewNames.size());
    for (std::size_t c = 0; c < rig->cameras.size(); ++c) {
        if (views[c].empty())
            continue;
        const calib::Camera& before = rig->cameras[c];
        if (before.model == calib::LensModel::ftheta) { // a capture's ftheta camera: kept, the others go on
            cameras.push_back({{"slot", c}, {"id", before.id}, {"views", views[c].size()}, {"calibrated", false},
                               {"reason", "the ftheta lens has no OpenCV calibration model"}});
            if (!jsonOutput)
                std::printf("  %-8s kept: the ftheta lens has no OpenCV calibration model\n", before.id.c_str());
            continue;
        }
        std::vector<calib::TargetCorners> found;
        for (const auto& v : views[c]) {
            if (v.width != before.width || v.height != before.height)
                return failWith("camera " + before.id + ": a view is " + std::to_string(v.width) + "x" +
                                    std::to_string(v.height) + ", the rig's camera " + std::to_string(before.width) +
                                    "x" + std::to_string(before.height),
                                kExitUsage);
            auto corners = calib::findChessboard(v, board);
            if (!corners)
                return failWith(corners.error().describe(), kExitFailure);
            if (*corners)
                found.push_back(std::move(**corners));
        }
        nlohmann::json entry = {{"slot", c}, {"id", before.id}, {"views", views[c].size()}, {"boards_found", found.size()}};
        if (found.size() < 3) {
            entry["calibrated"] = false;
            entry["reason"] = "the whole board in " + std::to_string(found.size()) + " view(s); 3 needed";
            if (!jsonOutput)
                std::printf("  %-8s %2zu/%-2zu  kept: the whole board in fewer than 3 views\n", before.id.c_str(),
                            found.size(), views[c].size());
            cameras.push_back(entry);
            continue;
        }
        auto fit = calib::calibrateFromTarget(before, found, board, options);
        if (!fit)
            return failWith(fit.error().describe(),
                            fit.error().code() == Errc::invalid_argument ? kExitUsage : kExitFailure);
        const calib::Camera& after = fit->camera;
        fitted.cameras[c] = after;
        ++calibrated;
        entry["calibrated"] = true;
        entry["rms_px"] = fit->rmsPx;
        entry["view_rms_px"] = fit->viewRmsPx;
        entry["fx"] = {before.fx, after.fx};
        entry["fy"] = {before.fy, after.fy};
        entry["cx"] = {before.cx, after.cx};
        entry["cy"] = {before.cy, after.cy};
        entry["distortion"] = {before.distortion, after.distortion};
        entry["sigma_fx_percent"] = fit->fxSigmaPercent;
        entry["sigma_principal_px"] = {fit->principalSigmaPx.x(), fit->principalSigmaPx.y()};
        cameras.push_back(entry);
        if (!jsonOutput)
            std::printf("  %-8s %2zu/%-2zu  %8.3f  %8.2f -> %8.2f  %8.2f -> %8.2f  %7.2f -> %7.2f  %7.2f -> %7.2f"
                        "  (sigma fx %.2f %%, principal %.2f %.2f px)\n",
                        before.id.c_str(), found.size(), views[c].size(), fit->rmsPx, before.fx, after.fx, before.fy,
                        after.fy, before.cx, after.cx, before.cy, after.cy, fit->fxSigmaPercent,
                        fit->principalSigmaPx.x(), fit->principalSigmaPx.y());
    }
    if (calibrated == 0)
        return failWith("intrinsics: no camera found the whole board in 3 views: nothing calibrated, " + out +
                            " not written",
                        kExitFailure);
    const nlohmann::json report = {{"ok", true},      {"command", "intrinsics"}, {"rig", rigFile},
                                   {"out", out},      {"inputs", viewNames},     {"board", {board.columns, board.rows}},
                                   {"square_mm", board.squareMm}, {"cameras", cameras}};
    if (auto written = writeFileAtomic(out, calib::formatCamheadRig(fitted)); !written)
        return failWith(written.error().describe(), kExitFailure);
    if (!reportFile.empty())
        if (auto written = writeFileAtomic(reportFile, report.dump(2) + "\n"); !written)
            return failWith(written.error().describe(), kExitFailure);
    if (jsonOutput)
        std::cout << dumpJson(report) << "\n";
    else
        std::printf("camhead-calib: %zu camera(s) calibrated, wrote %s\n", calibrated, out.c_str());
    return kExitOk;
}

} // namespace camhead::calibcli
