// Intrinsic calibration of one camera from views of a chessboard target (issue #20 item 3: "intrinsics
// per camera from a calibration target"): the inner corners found in each view (OpenCV calib3d's
// detector and subpixel refinement), then OpenCV's calibration for the camera's lens model —
// calibrateCamera for pinhole (k1 k2 p1 p2 k3, the camhead order) and fisheye::calibrate for the
// equidistant fisheye (k1..k4) — started from the camera's current intrinsics.
//
// Why a target: overlaps between neighbours see only the border of each camera's image, where a
// principal-point shift and a small turn of a narrow pinhole move the pixels nearly alike (they
// differ by the factor 1 + x^2, about 1.3 at the edge of a 60-degree lens), so a rig of narrow
// cameras calibrated from overlaps alone trades one for the other. A target seen across the whole
// image is the usual way to separate them; the rig's rotations then come from the overlaps
// (calibrateRig with refine rotation only).
//
// Host-side only, and optional: without OpenCV (the aarch64 cross build) haveTargetCalibration()
// is false and both functions fail with Errc::unsupported.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/calib/camera.hpp"
#include "camhead/calib/rig_calibration.hpp"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace camhead::calib {

// The target: a chessboard of `columns` x `rows` inner corners (OpenCV's pattern size) with
// squares `squareMm` on a side. The square size scales the board's poses only; the intrinsics do
// not depend on it.
struct ChessboardSpec {
    int columns = 9;
    int rows = 6;
    double squareMm = 25;
};

// The inner corners, row by row as OpenCV orders them (pixel centres at integers, camhead's
// convention and OpenCV's alike).
using TargetCorners = std::vector<Eigen::Vector2d>;

bool haveTargetCalibration();

// The board's inner corners in `image`, refined to subpixel; nothing when the whole board is not
// found (partly outside, too small, blurred). Errors: invalid_argument for a pattern smaller than
// 3 x 3 or an empty image; unsupported without OpenCV.
Result<std::optional<TargetCorners>> findChessboard(const GreyImage& image, const ChessboardSpec& board);

struct TargetCalibration {
    Camera camera;               // `start` with fx, fy, cx, cy and the distortion fitted
    std::size_t views = 0;
    double rmsPx = 0;            // reprojection RMS over every corner of every view
    double fxSigmaPercent = 0;   // one standard deviation (pinhole: OpenCV's estimate; fisheye: 0, not given)
    Eigen::Vector2d principalSigmaPx = Eigen::Vector2d::Zero();
    std::vector<double> viewRmsPx; // per view
};

struct TargetOptions {
    // Hold fx / fy at start's ratio (pinhole: OpenCV's CALIB_FIX_ASPECT_RATIO; OpenCV's fisheye
    // fit has no such option and fits fx and fy apart).
    bool squarePixels = false;
    // Fit the pinhole's sixth-order radial term k3 (else held at start's). Off by default, as
    // OpenCV advises for lenses that are not wide: from a board that does not reach the image
    // corners k2 and k3 trade against each other and drag the principal point with them (on
    // rendered views of a 60-degree VGA camera, nine views: k3 fitted to -1.8).
    bool fitK3 = false;
};

// Fits `start`'s intrinsics to the views (at least 3, each the full board). Everything else of
// the camera (pose, field of view, vignetting, gain) is kept. Errors: invalid_argument for an
// ftheta camera (no OpenCV model), views of the wrong size or fewer than 3; refused when the fit
// fails or lands outside the model's range (a non-finite or non-positive focal length, a
// principal point off the sensor); unsupported without OpenCV.
Result<TargetCalibration> calibrateFromTarget(const Camera& start, const std::vector<TargetCorners>& views,
                                              const ChessboardSpec& board, const TargetOptions& options = {});

} // namespace camhead::calib
