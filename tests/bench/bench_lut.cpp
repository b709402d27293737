// LUT build time: camhead's builder against what an OpenCV user does for the same rig
// and panorama (cv::detail::SphericalWarper::buildMaps per camera plus FeatherBlender
// weight maps: the warped mask's distance transform).
//
//   lut.build.hemisphere49_cpd_1024x256    49-camera hemisphere, constant pixel density
//                                          (ours) vs spherical maps (OpenCV has no CPD)
//   lut.build.ring8_equirect_4096x2048     8-camera fisheye ring, equirect, gaussian K=2
//
// Counters: bytes_per_pixel of the LUT (ours) and of OpenCV's CV_32F x/y maps plus
// CV_32F weight maps over every camera's ROI (baseline). OpenCV's warper knows no
// lens distortion, so its maps are pinhole-only; the LUT uses the full camera model.
// Position accuracy, both against the full camera model (Camera::project of the
// pixel's direction, in double): error_max_px / error_mean_px. Ours is the
// builder's own estimate (u12.4 rounding plus twice each interpolated segment's
// measured midpoint error; tests/lut checks it bounds the true error). The
// baseline's is measured outside the timed loop at every 4th map pixel that both
// OpenCV and the model put on the sensor; its pinhole_error_*_px compare its maps
// with the distortion-free pinhole of the same K and R, i.e. its float arithmetic
// alone.
#include "bench_pair.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/stitching/detail/blenders.hpp>
#include <opencv2/stitching/detail/warpers.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace {

using namespace camhead;

const std::string kRigDir = std::string(CAMHEAD_SOURCE_DIR) + "/bsp/rigs/";

calib::Rig loadRigOrDie(const std::string& name)
{
    auto rig = calib::loadRig(kRigDir + name, calib::RigFormat::camhead);
    if (!rig) {
        std::fprintf(stderr, "%s\n", rig.error().describe().c_str());
        std::exit(1);
    }
    return *rig;
}

void ours(benchmark::State& state, const calib::Rig& rig, lut::GridParams params)
{
    auto grid = lut::PanoramaGrid::create(params);
    double bytesPerPixel = 0, errorMax = 0, errorMean = 0;
    for (auto _ : state) {
        auto built = lut::buildLut(rig, *grid, {});
        if (!built) {
            state.SkipWithError(built.error().describe().c_str());
            break;
        }
        bytesPerPixel = double(built->lut.entries.size() * 8) / double(built->lut.pixelCount());
        errorMax = built->stats.positionErrorMax;
        errorMean = built->stats.positionErrorMean;
        benchmark::DoNotOptimize(built->lut.entries.data());
    }
    state.counters["bytes_per_pixel"] = bytesPerPixel;
    state.counters["error_max_px"] = errorMax;
    state.counters["error_mean_px"] = errorMean;
}

// OpenCV's stitching world is x right, y down, z forward; ours is z up, x forward.
cv::Mat opencvRotation(const calib::Camera& camera)
{
    Eigen::Matrix3d toOpencv;
    toOpencv << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    const Eigen::Matrix3d r = toOpencv * camera.rotation;
    cv::Mat out(3, 3, CV_32F);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            out.at<float>(i, j) = static_cast<float>(r(i, j));
    return out;
}

// OpenCV's maps against the camera model: SphericalProjector::mapBackward's
// direction of each sampled map pixel, in double, projected by Camera::project
// (full model) and by the distortion-free pinhole of the same K and R.
struct MapAccuracy {
    double fullMax = 0, fullSum = 0, pinholeMax = 0, pinholeSum = 0;
    std::size_t count = 0;
};

void measureMaps(const calib::Camera& camera, const cv::Rect& roi, const cv::Mat& xmap,
                 const cv::Mat& ymap, double scale, MapAccuracy& out)
{
    Eigen::Matrix3d toOpencv;
    toOpencv << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    for (int i = 0; i < xmap.rows; i += 4)
        for (int j = 0; j < xmap.cols; j += 4) {
            const double mx = xmap.at<float>(i, j), my = ymap.at<float>(i, j);
            if (!(mx >= 0 && my >= 0 && mx <= camera.width - 1 && my <= camera.height - 1))
                continue;
            const double u = (roi.x + j) / scale, v = (roi.y + i) / scale;
            const double sinv = std::sin(std::numbers::pi - v);
            const Eigen::Vector3d opencvDirection(sinv * std::sin(u), std::cos(std::numbers::pi - v),
                                                  sinv * std::cos(u));
            const Eigen::Vector3d omega = toOpencv.transpose() * opencvDirection;
            const auto full = camera.project(omega);
            const Eigen::Vector3d ray = camera.rotation.transpose() * omega;
            if (!full || !camera.inSensor(*full) || !(ray.z() > 0))
                continue;
            const double px = camera.fx * ray.x() / ray.z() + camera.cx;
            const double py = camera.fy * ray.y() / ray.z() + camera.cy;
            const double fullError = std::hypot(mx - full->x(), my - full->y());
            const double pinholeError = std::hypot(mx - px, my - py);
            out.fullMax = std::max(out.fullMax, fullError);
            out.fullSum += fullError;
            out.pinholeMax = std::max(out.pinholeMax, pinholeError);
            out.pinholeSum += pinholeError;
            ++out.count;
        }
}

void baseline(benchmark::State& state, const calib::Rig& rig, int panoramaWidth)
{
    const float scale = static_cast<float>(panoramaWidth / (2 * std::numbers::pi));
    cv::detail::SphericalWarper warper(scale);
    double bytes = 0;
    for (auto _ : state) {
        bytes = 0;
        for (const auto& camera : rig.cameras) {
            cv::Mat k = (cv::Mat_<float>(3, 3) << float(camera.fx), 0, float(camera.cx), 0,
                         float(camera.fy), float(camera.cy), 0, 0, 1);
            cv::Mat xmap, ymap, maskWarped, weight;
            const cv::Rect roi = warper.buildMaps(cv::Size(camera.width, camera.height), k,
                                                  opencvRotation(camera), xmap, ymap);
            const cv::Mat mask(camera.height, camera.width, CV_8U, cv::Scalar(255));
            cv::remap(mask, maskWarped, xmap, ymap, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
            cv::detail::createWeightMap(maskWarped, 0.02f, weight); // FeatherBlender's default sharpness
            bytes += double(roi.area()) * (4 + 4 + 4);
            benchmark::DoNotOptimize(weight.data);
        }
    }
    state.counters["bytes_per_pixel"] = bytes / (double(panoramaWidth) * panoramaWidth / 2);
    MapAccuracy accuracy; // untimed: the maps once more, sampled
    for (const auto& camera : rig.cameras) {
        cv::Mat k = (cv::Mat_<float>(3, 3) << float(camera.fx), 0, float(camera.cx), 0, float(camera.fy),
                     float(camera.cy), 0, 0, 1);
        cv::Mat xmap, ymap;
        const cv::Rect roi =
            warper.buildMaps(cv::Size(camera.width, camera.height), k, opencvRotation(camera), xmap, ymap);
        measureMaps(camera, roi, xmap, ymap, scale, accuracy);
    }
    const double samples = double(std::max<std::size_t>(accuracy.count, 1));
    state.counters["error_max_px"] = accuracy.fullMax;
    state.counters["error_mean_px"] = accuracy.fullSum / samples;
    state.counters["pinhole_error_max_px"] = accuracy.pinholeMax;
    state.counters["pinhole_error_mean_px"] = accuracy.pinholeSum / samples;
}

const int registered = [] {
    static const calib::Rig hemisphere = loadRigOrDie("hemisphere49-vga.json");
    static const calib::Rig ring = loadRigOrDie("ring8-imx219.json");
    auto cpd = lut::PanoramaGrid::defaults(lut::GridType::cpd, 1024, 256);
    cpd.latMin = 0; // the hemisphere
    const auto equirect = lut::PanoramaGrid::defaults(lut::GridType::equirect, 4096, 2048);
    bench::registerPair(
        "lut.build.hemisphere49_cpd_1024x256", "opencv SphericalWarper::buildMaps + feather weights",
        [cpd](benchmark::State& s) { ours(s, hemisphere, cpd); },
        [](benchmark::State& s) { baseline(s, hemisphere, 1024); }, benchmark::kMillisecond);
    bench::registerPair(
        "lut.build.ring8_equirect_4096x2048", "opencv SphericalWarper::buildMaps + feather weights",
        [equirect](benchmark::State& s) { ours(s, ring, equirect); },
        [](benchmark::State& s) { baseline(s, ring, 4096); }, benchmark::kMillisecond);
    return 0;
}();

} // namespace

BENCHMARK_MAIN();
