// ROI views at source resolution (issue #21 item 4): a rectilinear view stitched by the stitcher
// model from the camera frames against the same view resampled from the stitched panorama (the
// crop a CPU layout makes), both against an ideal rectilinear camera looking at the scene photo
// from the view's pose. Shared by test_hal_emu ([view], reduced size) and view_sharpness (by hand).
// No Catch: errors come back as text.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "stitcher_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace camhead::test {

// The value after argv[i] of a by-hand measurement's option (i moves to it); a missing value
// ends the program with exit 2.
inline const char* optionValue(int argc, char** argv, int& i)
{
    if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
    }
    return argv[++i];
}

// Bilinear linear-light sample of an equirect photo in direction d; `sphere` is the full-sphere
// equirect grid whose pixelOf maps directions to the photo (any size: it is scaled to the photo).
inline double photoAt(const image::ImageF& photo, const lut::PanoramaGrid& sphere, const Eigen::Vector3d& d, int c)
{
    const auto p = sphere.pixelOf(d);
    if (!p)
        return 0;
    const double x = std::clamp(p->x() / sphere.width() * photo.width - 0.5, 0.0, photo.width - 1.0);
    const double y = std::clamp(p->y() / sphere.height() * photo.height - 0.5, 0.0, photo.height - 1.0);
    const int x0 = int(x), y0 = int(y), x1 = std::min(x0 + 1, photo.width - 1), y1 = std::min(y0 + 1, photo.height - 1);
    const double fx = x - x0, fy = y - y0;
    return (1 - fy) * ((1 - fx) * photo.at(x0, y0, c) + fx * photo.at(x1, y0, c)) +
           fy * ((1 - fx) * photo.at(x0, y1, c) + fx * photo.at(x1, y1, c));
}

// Every camera of `rig` looking at the photo (12-bit linear codes, bilinear), on two threads.
inline SourceFrames renderSources(const calib::Rig& rig, const image::ImageF& photo, const lut::PanoramaGrid& sphere)
{
    SourceFrames sources{rig.cameras.at(0).width, rig.cameras.at(0).height, {}};
    sources.cameras.resize(rig.cameras.size());
    auto render = [&](std::size_t c) {
        const auto& camera = rig.cameras[c];
        auto& frame = sources.cameras[c];
        frame.resize(std::size_t(camera.width) * std::size_t(camera.height) * 3);
        std::size_t i = 0;
        for (int y = 0; y < camera.height; ++y)
            for (int x = 0; x < camera.width; ++x) {
                const Eigen::Vector3d d = camera.unproject(Eigen::Vector2d(x, y));
                for (int ch = 0; ch < 3; ++ch)
                    frame[i++] = std::uint16_t(std::lround(std::clamp(photoAt(photo, sphere, d, ch), 0.0, 1.0) * 4095));
            }
    };
    std::thread other([&] {
        for (std::size_t c = 1; c < rig.cameras.size(); c += 2)
            render(c);
    });
    for (std::size_t c = 0; c < rig.cameras.size(); c += 2)
        render(c);
    other.join();
    return sources;
}

// A LUT of `grid` for `rig` with the daemon's defaults (Gaussian, K=2), serialized.
inline std::string buildLutFile(const calib::Rig& rig, const lut::PanoramaGrid& grid, double sigmaD,
                                std::vector<std::uint8_t>& bytes, lut::Lut* keep = nullptr)
{
    lut::BuildOptions options;
    options.sigmaD = sigmaD;
    options.threads = 2;
    auto built = lut::buildLut(rig, grid, options);
    if (!built)
        return built.error().describe();
    auto file = lut::serializeLut(built->lut);
    if (!file)
        return file.error().describe();
    bytes = std::move(*file);
    if (keep)
        *keep = std::move(built->lut);
    return {};
}

// The head, the scene and the stitched panorama every view of a measurement shares.
struct ViewScene {
    calib::Rig rig;
    image::ImageF photo;
    std::optional<lut::PanoramaGrid> sphere;   // full-sphere equirect of the photo (set by the caller)
    std::optional<lut::PanoramaGrid> panorama; // the stitched panorama's grid (prepareViewScene)
    SourceFrames sources;
    std::vector<std::uint8_t> panoramaPixels; // RGB888, rows packed, linear
    double sigmaD = 200;
};

// Renders the sources and stitches the panorama (equirect panoWidth x panoWidth/2).
inline std::string prepareViewScene(ViewScene& scene, int panoWidth)
{
    auto pano = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, panoWidth, panoWidth / 2));
    if (!pano)
        return pano.error().describe();
    scene.panorama = *pano;
    if (!scene.sphere)
        return "no sphere grid for the photo";
    scene.sources = renderSources(scene.rig, scene.photo, *scene.sphere);
    std::vector<std::uint8_t> lut;
    if (auto e = buildLutFile(scene.rig, *scene.panorama, scene.sigmaD, lut); !e.empty())
        return "panorama LUT: " + e;
    auto run = runStitcherModel(lut, scene.sources, regs::panohead::stitcher::CTRL::BLEND::GAUSSIAN, true);
    if (!run.error.empty())
        return "panorama: " + run.error;
    scene.panoramaPixels = std::move(run.pixels);
    return {};
}

struct ViewPose {
    double yawDeg = 0, pitchDeg = 0, hfovDeg = 60;
};

struct ViewFigures {
    double psnrView = 0, psnrCrop = 0; // dB against the rectilinear rendering, covered pixels
    // Gradient energy (mean squared difference of horizontal and vertical neighbours, green,
    // 8-bit linear codes) of the view, the crop and the rendering; sharpness = energy / the rendering's.
    double energyView = 0, energyCrop = 0, energyReference = 0;
    double coveredFraction = 0; // of the view's pixels, those the view's LUT covers
    double sharpnessView() const { return energyReference > 0 ? energyView / energyReference : 0; }
    double sharpnessCrop() const { return energyReference > 0 ? energyCrop / energyReference : 0; }
    std::vector<std::uint8_t> view, crop, reference; // RGB888 rows packed (for --dump)
};

// Bilinear sample of an RGB888 equirect panorama at continuous grid coordinates (longitude wraps).
inline double panoramaAt(const std::vector<std::uint8_t>& pixels, int width, int height, Eigen::Vector2d p, int c)
{
    const double x = p.x() - 0.5, y = std::clamp(p.y() - 0.5, 0.0, height - 1.0);
    const int x0 = int(std::floor(x)), y0 = int(y), y1 = std::min(y0 + 1, height - 1);
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int u, int v) {
        u = ((u % width) + width) % width;
        return double(pixels[(std::size_t(v) * std::size_t(width) + std::size_t(u)) * 3 + std::size_t(c)]);
    };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x0 + 1, y1));
}

// One view: its own rectilinear LUT through the stitcher model, the crop of the scene's
// panorama, the rendering; figures over the pixels the view's LUT covers.
inline std::string measureView(const ViewScene& scene, const ViewPose& pose, int width, int height, ViewFigures& f)
{
    constexpr double deg = std::numbers::pi / 180;
    lut::GridParams params;
    params.type = lut::GridType::rectilinear;
    params.width = width;
    params.height = height;
    params.yaw = pose.yawDeg * deg;
    params.pitch = pose.pitchDeg * deg;
    params.hfov = pose.hfovDeg * deg;
    auto grid = lut::PanoramaGrid::create(params);
    if (!grid)
        return grid.error().describe();
    std::vector<std::uint8_t> lutFile;
    lut::Lut lut;
    if (auto e = buildLutFile(scene.rig, *grid, scene.sigmaD, lutFile, &lut); !e.empty())
        return "view LUT: " + e;
    auto run = runStitcherModel(lutFile, scene.sources, regs::panohead::stitcher::CTRL::BLEND::GAUSSIAN, true);
    if (!run.error.empty())
        return "view: " + run.error;
    const std::size_t n = std::size_t(width) * std::size_t(height);
    f.view = std::move(run.pixels);
    f.crop.assign(n * 3, 0);
    f.reference.assign(n * 3, 0);
    std::vector<char> covered(n, 0);
    double seView = 0, seCrop = 0;
    std::size_t count = 0;
    for (int v = 0; v < height; ++v)
        for (int u = 0; u < width; ++u) {
            const std::size_t i = std::size_t(v) * std::size_t(width) + std::size_t(u);
            const Eigen::Vector3d d = grid->direction(u, v);
            const auto p = scene.panorama->pixelOf(d);
            for (int c = 0; c < 3; ++c) {
                const double ref = std::clamp(photoAt(scene.photo, *scene.sphere, d, c), 0.0, 1.0) * 255;
                const double crop = p ? panoramaAt(scene.panoramaPixels, scene.panorama->width(), scene.panorama->height(), *p, c) : 0;
                f.reference[i * 3 + std::size_t(c)] = std::uint8_t(std::lround(ref));
                f.crop[i * 3 + std::size_t(c)] = std::uint8_t(std::lround(crop));
                if (!lut.at(u, v, 0).empty()) {
                    seView += (f.view[i * 3 + std::size_t(c)] - ref) * (f.view[i * 3 + std::size_t(c)] - ref);
                    seCrop += (crop - ref) * (crop - ref);
                }
            }
            if (!lut.at(u, v, 0).empty()) {
                covered[i] = 1;
                ++count;
            }
        }
    if (count == 0)
        return "no camera sees the view";
    auto psnr = [&](double se) { return 10 * std::log10(255.0 * 255.0 / std::max(se / double(count * 3), 1e-12)); };
    f.psnrView = psnr(seView);
    f.psnrCrop = psnr(seCrop);
    f.coveredFraction = double(count) / double(n);
    auto energy = [&](const std::vector<std::uint8_t>& img) {
        double sum = 0;
        std::size_t pairs = 0;
        for (int v = 0; v + 1 < height; ++v)
            for (int u = 0; u + 1 < width; ++u) {
                const std::size_t i = std::size_t(v) * std::size_t(width) + std::size_t(u);
                if (!covered[i] || !covered[i + 1] || !covered[i + std::size_t(width)])
                    continue;
                const double g = img[i * 3 + 1];
                const double gx = img[(i + 1) * 3 + 1] - g, gy = img[(i + std::size_t(width)) * 3 + 1] - g;
                sum += gx * gx + gy * gy;
                ++pairs;
            }
        return pairs ? sum / double(pairs) : 0;
    };
    f.energyView = energy(f.view);
    f.energyCrop = energy(f.crop);
    f.energyReference = energy(f.reference);
    return {};
}

} // namespace camhead::test
