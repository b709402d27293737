// Rig calibration judged end to end (issue #20 item 5): run by hand, not by ctest.
//
//   build/tests/calib/calibration_stream_check --scene PHOTO --truth TRUTH.json
//       [--rig LABEL=RIG.json]... [--panorama LABEL=PANORAMA.png]...
//
// --rig: a rig against the truth camheadd's sensors rendered through (--emu-truth-rig): per camera
// the rotation error after removing the best common rotation (the overlaps cannot see a turn of
// the whole head), the focal and principal point errors and the gain error, as median / max.
// --panorama: an equirect panorama camheadd wrote (--output png:DIR) of the scene PHOTO, against
// the photo on the same grid, in covered pixels (not black): PSNR after the best gain per channel
// (the daemon's exposure and tone map scale the output; both panoramas of a comparison get the
// same treatment), in the linear domain of the PNG's sRGB coding, on an 8-bit scale.
#include "../hal_emu/view_quality.hpp"

#include "camhead/calib/rig_calibration.hpp"
#include "camhead/calib/rig_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

using namespace camhead;

namespace {

std::pair<double, double> medianMax(std::vector<double> v)
{
    if (v.empty())
        return {0, 0};
    std::sort(v.begin(), v.end());
    return {v[v.size() / 2], v.back()};
}

std::pair<std::string, std::string> labelled(const std::string& text)
{
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0)
        return {text, text};
    return {text.substr(0, eq), text.substr(eq + 1)};
}

} // namespace

int main(int argc, char** argv)
{
    std::string scenePath, truthPath;
    std::vector<std::pair<std::string, std::string>> rigs, panoramas;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (i + 1 >= argc) {
            std::fprintf(stderr, "%s needs a value\n", a.c_str());
            return 2;
        }
        const std::string v = argv[++i];
        if (a == "--scene")
            scenePath = v;
        else if (a == "--truth")
            truthPath = v;
        else if (a == "--rig")
            rigs.push_back(labelled(v));
        else if (a == "--panorama")
            panoramas.push_back(labelled(v));
        else {
            std::fprintf(stderr, "usage: calibration_stream_check --scene PHOTO --truth TRUTH.json "
                                 "[--rig LABEL=RIG.json]... [--panorama LABEL=PANORAMA.png]...\n");
            return 2;
        }
    }
    auto truth = calib::loadRig(truthPath, calib::RigFormat::camhead);
    if (!truth) {
        std::fprintf(stderr, "%s\n", truth.error().describe().c_str());
        return 2;
    }
    std::printf("  rig            rotation aligned (deg)   focal (%%)         principal (px)    gain (%%)\n"
                "                 median    max           median   max     median   max     median   max\n");
    for (const auto& [label, path] : rigs) {
        auto rig = calib::loadRig(path, calib::RigFormat::camhead);
        if (!rig || rig->cameras.size() != truth->cameras.size()) {
            std::fprintf(stderr, "%s: %s\n", path.c_str(), rig ? "another number of cameras than the truth" : rig.error().describe().c_str());
            return 2;
        }
        const auto e = calib::compareToTruth(*rig, *truth);
        std::vector<double> gain;
        for (std::size_t c = 0; c < rig->cameras.size(); ++c)
            gain.push_back(100 * std::abs(rig->cameras[c].gain / truth->cameras[c].gain - 1));
        const auto [rm, rx] = medianMax(e.rotationAlignedDeg);
        const auto [fm, fx] = medianMax(e.focalPercent);
        const auto [pm, px] = medianMax(e.principalPx);
        const auto [gm, gx] = medianMax(gain);
        std::printf("  %-14s %7.4f %7.4f         %7.4f %7.4f   %6.3f %6.3f   %6.3f %6.3f\n", label.c_str(), rm, rx, fm, fx,
                    pm, px, gm, gx);
    }
    if (panoramas.empty())
        return 0;
    auto scene = image::readLinear(scenePath);
    if (!scene || scene->channels != 3) {
        std::fprintf(stderr, "%s: %s\n", scenePath.c_str(), scene ? "not an RGB image" : scene.error().describe().c_str());
        return 2;
    }
    std::printf("  panorama       size        covered   PSNR (dB, gain fitted)   gains R G B\n");
    for (const auto& [label, path] : panoramas) {
        auto pano = image::readLinear(path);
        if (!pano || pano->channels != 3) {
            std::fprintf(stderr, "%s: %s\n", path.c_str(), pano ? "not an RGB image" : pano.error().describe().c_str());
            return 2;
        }
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, pano->width, pano->height));
        auto sphere = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, scene->width, scene->height));
        if (!grid || !sphere) {
            std::fprintf(stderr, "%s: no equirect grid of its size\n", path.c_str());
            return 2;
        }
        // Covered: any channel above zero. Per channel the least-squares gain g = sum(p r) / sum(p p).
        std::vector<std::size_t> covered;
        std::vector<double> reference(pano->samples.size());
        double pr[3] = {0, 0, 0}, pp[3] = {0, 0, 0};
        for (int y = 0; y < pano->height; ++y)
            for (int x = 0; x < pano->width; ++x) {
                const std::size_t i = (std::size_t(y) * std::size_t(pano->width) + std::size_t(x)) * 3;
                if (pano->samples[i] <= 0 && pano->samples[i + 1] <= 0 && pano->samples[i + 2] <= 0)
                    continue;
                covered.push_back(i);
                const Eigen::Vector3d d = grid->direction(x, y);
                for (int c = 0; c < 3; ++c) {
                    reference[i + std::size_t(c)] = std::clamp(test::photoAt(*scene, *sphere, d, c), 0.0, 1.0);
                    pr[c] += pano->samples[i + std::size_t(c)] * reference[i + std::size_t(c)];
                    pp[c] += double(pano->samples[i + std::size_t(c)]) * pano->samples[i + std::size_t(c)];
                }
            }
        double g[3];
        for (int c = 0; c < 3; ++c)
            g[c] = pp[c] > 0 ? pr[c] / pp[c] : 1;
        double se = 0;
        for (std::size_t i : covered)
            for (int c = 0; c < 3; ++c) {
                const double d = 255 * (g[c] * pano->samples[i + std::size_t(c)] - reference[i + std::size_t(c)]);
                se += d * d;
            }
        const double mse = covered.empty() ? 0 : se / double(3 * covered.size());
        std::printf("  %-14s %5dx%-5d  %6.1f %%  %8.2f                 %.3f %.3f %.3f\n", label.c_str(), pano->width,
                    pano->height, 100.0 * double(covered.size()) / (double(pano->width) * pano->height),
                    mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0, g[0], g[1], g[2]);
    }
    return 0;
}
