// Intrinsics from chessboard views through OpenCV calib3d (camhead/calib/target_calibration.hpp).
#include "camhead/calib/target_calibration.hpp"

#if CAMHEAD_HAVE_OPENCV_CALIB3D
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include <algorithm>
#include <cmath>
#include <string>

namespace camhead::calib {

#if CAMHEAD_HAVE_OPENCV_CALIB3D

bool haveTargetCalibration() { return true; }

namespace {

Status checkBoard(const ChessboardSpec& board)
{
    if (board.columns < 3 || board.rows < 3 || board.columns > 64 || board.rows > 64)
        return fail(Errc::invalid_argument, "a chessboard needs 3 to 64 inner corners each way, not " +
                                                std::to_string(board.columns) + "x" + std::to_string(board.rows));
    if (!std::isfinite(board.squareMm) || board.squareMm <= 0)
        return fail(Errc::invalid_argument, "the chessboard's square size must be a positive length");
    return ok();
}

// The board's corners in its own plane (z = 0), millimetres, in OpenCV's row-major order.
// Single precision: calibrateCamera takes no other (1e-5 px at a 4096-pixel sensor).
std::vector<cv::Point3f> boardPoints(const ChessboardSpec& board)
{
    std::vector<cv::Point3f> points;
    for (int r = 0; r < board.rows; ++r)
        for (int c = 0; c < board.columns; ++c)
            points.emplace_back(float(c * board.squareMm), float(r * board.squareMm), 0.0f);
    return points;
}

} // namespace

Result<std::optional<TargetCorners>> findChessboard(const GreyImage& image, const ChessboardSpec& board)
{
    if (auto s = checkBoard(board); !s)
        return fail(s.error());
    if (image.width <= 0 || image.height <= 0 ||
        image.pixels.size() != std::size_t(image.width) * std::size_t(image.height))
        return fail(Errc::invalid_argument, "an empty or inconsistent image");
    const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
    std::vector<cv::Point2f> corners;
    const cv::Size pattern(board.columns, board.rows);
    if (!cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return std::optional<TargetCorners>{};
    // The subpixel window: under half the smallest corner spacing (a window reaching the next
    // corner pulls towards it), at most OpenCV's customary 11 x 11.
    double spacing = 1e9;
    for (int r = 0; r < board.rows; ++r)
        for (int c = 0; c + 1 < board.columns; ++c) {
            const auto d = corners[std::size_t(r * board.columns + c + 1)] - corners[std::size_t(r * board.columns + c)];
            spacing = std::min(spacing, double(std::hypot(d.x, d.y)));
        }
    const int half = std::clamp(int(spacing * 0.4), 2, 11);
    cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-4));
    TargetCorners out;
    out.reserve(corners.size());
    for (const auto& p : corners)
        out.emplace_back(double(p.x), double(p.y));
    return std::optional<TargetCorners>{std::move(out)};
}

Result<TargetCalibration> calibrateFromTarget(const Camera& start, const std::vector<TargetCorners>& views,
                                              const ChessboardSpec& board, const TargetOptions& options)
{
    if (auto s = checkBoard(board); !s)
        return fail(s.error());
    if (start.model == LensModel::ftheta)
        return fail(Errc::invalid_argument, "camera " + start.id +
                                                ": the ftheta lens has no OpenCV calibration model (pinhole or fisheye)");
    if (views.size() < 3)
        return fail(Errc::invalid_argument, "camera " + start.id + ": " + std::to_string(views.size()) +
                                                " view(s) of the target; intrinsics need at least 3");
    const std::size_t corners = std::size_t(board.columns) * std::size_t(board.rows);
    const auto object = boardPoints(board);
    std::vector<std::vector<cv::Point3f>> objectPoints;
    std::vector<std::vector<cv::Point2f>> imagePoints;
    for (const auto& v : views) {
        if (v.size() != corners)
            return fail(Errc::invalid_argument, "camera " + start.id + ": a view has " + std::to_string(v.size()) +
                                                    " corners, the board " + std::to_string(corners));
        std::vector<cv::Point2f> p;
        for (const auto& c : v) {
            if (!c.allFinite() || c.x() < -0.5 || c.y() < -0.5 || c.x() > start.width - 0.5 || c.y() > start.height - 0.5)
                return fail(Errc::invalid_argument, "camera " + start.id + ": a corner lies outside the " +
                                                        std::to_string(start.width) + "x" + std::to_string(start.height) +
                                                        " sensor");
            p.emplace_back(float(c.x()), float(c.y()));
        }
        objectPoints.push_back(object);
        imagePoints.push_back(std::move(p));
    }
    const cv::Size size(start.width, start.height);
    cv::Matx33d k(start.fx, 0, start.cx, 0, start.fy, start.cy, 0, 0, 1);
    TargetCalibration out;
    out.camera = start;
    out.views = views.size();
    std::vector<cv::Mat> rvecs, tvecs;
    try {
        if (start.model == LensModel::pinhole) {
            cv::Mat d = (cv::Mat_<double>(1, 5) << start.distortion[0], start.distortion[1], start.distortion[2],
                         start.distortion[3], start.distortion[4]);
            cv::Mat k64(k), stdIntrinsics, stdExtrinsics, perView;
            out.rmsPx = cv::calibrateCamera(objectPoints, imagePoints, size, k64, d, rvecs, tvecs, stdIntrinsics,
                                            stdExtrinsics, perView,
                                            cv::CALIB_USE_INTRINSIC_GUESS | (options.squarePixels ? cv::CALIB_FIX_ASPECT_RATIO : 0) |
                                                (options.fitK3 ? 0 : cv::CALIB_FIX_K3));
            k = cv::Matx33d(k64);
            for (int i = 0; i < 5; ++i)
                out.camera.distortion[std::size_t(i)] = d.at<double>(i);
            // stdDeviationsIntrinsics: fx fy cx cy k1 k2 p1 p2 k3 ... (with the aspect ratio
            // fixed, fx is tied to fy and its entry is 0: the larger of the two is the focal's)
            out.fxSigmaPercent = 100 * std::max(stdIntrinsics.at<double>(0), stdIntrinsics.at<double>(1)) / k(0, 0);
            out.principalSigmaPx = {stdIntrinsics.at<double>(2), stdIntrinsics.at<double>(3)};
            for (int i = 0; i < perView.rows; ++i)
                out.viewRmsPx.push_back(perView.at<double>(i));
        } else {
            cv::Vec4d d(start.distortion[0], start.distortion[1], start.distortion[2], start.distortion[3]);
            out.rmsPx = cv::fisheye::calibrate(objectPoints, imagePoints, size, k, d, rvecs, tvecs,
                                               cv::fisheye::CALIB_USE_INTRINSIC_GUESS |
                                                   cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW,
                                               cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
            for (int i = 0; i < 4; ++i)
                out.camera.distortion[std::size_t(i)] = d[i];
            for (std::size_t v = 0; v < objectPoints.size(); ++v) {
                std::vector<cv::Point2f> projected;
                cv::fisheye::projectPoints(objectPoints[v], projected, rvecs[v], tvecs[v], k, d);
                double se = 0;
                for (std::size_t i = 0; i < projected.size(); ++i) {
                    const auto e = projected[i] - imagePoints[v][i];
                    se += e.x * e.x + e.y * e.y;
                }
                out.viewRmsPx.push_back(std::sqrt(se / double(projected.size())));
            }
        }
    } catch (const cv::Exception& e) {
        return fail(Errc::refused, "camera " + start.id + ": OpenCV's calibration failed: " + e.what());
    }
    out.camera.fx = k(0, 0);
    out.camera.fy = k(1, 1);
    out.camera.cx = k(0, 2);
    out.camera.cy = k(1, 2);
    const Camera& c = out.camera;
    const bool finite = std::isfinite(c.fx) && std::isfinite(c.fy) && std::isfinite(c.cx) && std::isfinite(c.cy) &&
                        std::all_of(c.distortion.begin(), c.distortion.end(), [](double v) { return std::isfinite(v); }) &&
                        std::isfinite(out.rmsPx);
    if (!finite || c.fx <= 0 || c.fy <= 0 || c.cx < 0 || c.cy < 0 || c.cx > c.width - 1 || c.cy > c.height - 1)
        return fail(Errc::refused, "camera " + start.id + ": the target fit left the lens model's range (fx " +
                                       std::to_string(c.fx) + ", principal point " + std::to_string(c.cx) + ", " +
                                       std::to_string(c.cy) + "): too few or too similar views");
    return out;
}

#else

bool haveTargetCalibration() { return false; }

Result<std::optional<TargetCorners>> findChessboard(const GreyImage&, const ChessboardSpec&)
{
    return fail(Errc::unsupported, "this build has no target calibration (built without OpenCV calib3d)");
}

Result<TargetCalibration> calibrateFromTarget(const Camera&, const std::vector<TargetCorners>&, const ChessboardSpec&,
                                              const TargetOptions&)
{
    return fail(Errc::unsupported, "this build has no target calibration (built without OpenCV calib3d)");
}

#endif

} // namespace camhead::calib
