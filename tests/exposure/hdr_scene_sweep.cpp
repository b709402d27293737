// HDR exposure placement over generated scenes (issue 21 item 3): not a ctest (CPU budget), run by hand:
//
//   build/tests/exposure/hdr_scene_sweep [--frames N] [--width W] [--scenes N] [--seed-base B]
//                                        [--modes a,b,...]
//
// --seed-base B takes the scenes B .. B+N-1 (default 0): other procedural seeds and other turns and
// scales of the shared maps, to check a placement on scenes it was not developed on.
// Scenes: procedural equirect HDR maps, deterministic from a seed (sky gradient, sun disc, deep
// shadows, an interior with bright windows; 10-20 stops), and the shared maps in
// ../shared/data/hdr turned in yaw and scaled in radiance. Each mode runs `frames` frames on the
// emulated ring8 head (1/8 scale cameras, the stitcher model) and is compared with `--ae global
// --hdr off` by the metric of test_hdr_maps: clipped = the stitcher's HDR_STAT clipped high + low
// fraction of covered pixels, stops = log2(max / min) of the correctly exposed radiance. Prints
// one line per scene and mode, then per mode min / median / max of the clipped reduction and of
// the stop gain, and how many scenes meet both goals (-80 % clipped, +4 stops).
#include "hdr_head.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace camhead;
using namespace camhead::exposure;

namespace {

struct Scene {
    std::string name;
    hal::emu::RadianceMap map;
};

// A procedural map of W x W/2 from `seed`: the scene's darkest deliberate radiance is about
// 2^-(range/2) and its sun about 2^(range/2) around a sky of ~1.
Scene procedural(std::uint32_t seed, int W)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uni(0, 1);
    const int H = W / 2;
    const double range = 10 + 10 * uni(rng); // stops from the deepest shadow to the sun
    const double level = std::exp2(uni(rng) * 6 - 3); // overall scale: the scene is not near 1
    const int kind = int(seed % 3);              // 0: outdoor, 1: interior with windows, 2: mixed
    const double sunStops = range * (0.55 + 0.2 * uni(rng));
    const double shadowStops = range - sunStops;
    const double sunPhi = uni(rng) * 2 * std::numbers::pi, sunTheta = (0.1 + 0.6 * uni(rng)) * std::numbers::pi / 2;
    const double sunRadius = (0.5 + 2 * uni(rng)) * std::numbers::pi / 180;
    struct Box {
        double phi0, phi1, theta0, theta1, radiance;
    };
    std::vector<Box> boxes;
    const int nBoxes = 3 + int(uni(rng) * 6);
    for (int i = 0; i < nBoxes; ++i) {
        const double phi = uni(rng) * 2 * std::numbers::pi, width = (0.05 + 0.5 * uni(rng));
        const double theta = (uni(rng) - 0.8) * std::numbers::pi / 2, height = 0.1 + 0.6 * uni(rng);
        // Shadows outdoors, bright windows in an interior, either in the mixed scene.
        const bool window = kind == 1 || (kind == 2 && uni(rng) < 0.5);
        const double stops = window ? sunStops * (0.4 + 0.5 * uni(rng)) : -shadowStops * (0.5 + 0.5 * uni(rng));
        boxes.push_back({phi, phi + width, theta, theta + height, std::exp2(stops)});
    }
    std::vector<float> rgb(std::size_t(W) * std::size_t(H) * 3);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const auto d = hal::emu::RadianceMap::mapToDirection(x + 0.5, y + 0.5, W, H);
            const double theta = std::atan2(d.z, std::hypot(d.x, d.y));
            double phi = std::atan2(d.y, d.x);
            if (phi < 0)
                phi += 2 * std::numbers::pi;
            double r;
            if (kind == 1) {
                // Interior: dim walls, darker floor and ceiling corners.
                r = std::exp2(-shadowStops * (0.3 + 0.4 * std::abs(std::sin(2 * phi)) * (1 - std::abs(theta))));
            } else if (theta > 0) {
                r = std::exp2(1 - 2 * theta / std::numbers::pi * 2); // sky: bright horizon, darker zenith
            } else {
                r = 0.05 + 0.1 * (1 + std::sin(7 * phi) * std::cos(5 * theta)); // ground with texture
            }
            for (const auto& b : boxes) {
                const double dp = std::remainder(phi - b.phi0, 2 * std::numbers::pi);
                if (dp >= 0 && dp < b.phi1 - b.phi0 && theta >= b.theta0 && theta < b.theta1)
                    r = b.radiance * (0.7 + 0.3 * std::cos(13 * phi + 11 * theta));
            }
            if (kind != 1) {
                const double c = std::sin(theta) * std::sin(sunTheta) +
                                 std::cos(theta) * std::cos(sunTheta) * std::cos(phi - sunPhi);
                const double angle = std::acos(std::clamp(c, -1.0, 1.0));
                if (angle < sunRadius)
                    r = std::exp2(sunStops);
                else if (angle < 6 * sunRadius)
                    r += std::exp2(sunStops - 4) * (6 * sunRadius - angle) / (5 * sunRadius); // glare
            }
            r *= level;
            const std::size_t i = (std::size_t(y) * std::size_t(W) + std::size_t(x)) * 3;
            rgb[i] = float(r);
            rgb[i + 1] = float(r);
            rgb[i + 2] = float(r * (kind == 1 ? 0.9 : 1.1));
        }
    const char* kinds[] = {"outdoor", "interior", "mixed"};
    char name[96];
    std::snprintf(name, sizeof name, "gen%02u-%s-%.1fst", seed, kinds[kind], range);
    return {name, hal::emu::RadianceMap(W, H, std::move(rgb))};
}

// A shared map turned by `yawDeg` and scaled by 2^stops in radiance.
Scene shared(const char* file, double yawDeg, double stops)
{
    const auto base = test::loadHdrMap(file);
    const int W = base.width(), H = base.height();
    const int shift = int(std::lround(yawDeg / 360 * W)) % W;
    std::vector<float> rgb(std::size_t(W) * std::size_t(H) * 3);
    const float k = float(std::exp2(stops));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const auto r = base.sampleMap((x + shift) % W + 0.5, y + 0.5);
            const std::size_t i = (std::size_t(y) * std::size_t(W) + std::size_t(x)) * 3;
            rgb[i] = float(r.r) * k;
            rgb[i + 1] = float(r.g) * k;
            rgb[i + 2] = float(r.b) * k;
        }
    char name[96];
    std::snprintf(name, sizeof name, "%s-yaw%.0f-%+.1fst", file, yawDeg, stops);
    return {name, hal::emu::RadianceMap(W, H, std::move(rgb))};
}

struct Mode {
    std::string name;
    ControllerConfig config;
};

std::vector<Mode> modes(const std::string& list)
{
    std::vector<Mode> all;
    auto add = [&](const std::string& name, const char* ratio) {
        ControllerConfig c;
        c.ae = AeMode::global;
        c.hdr = HdrMode::pairs;
        if (!parseHdrRatio(ratio, c))
            throw std::runtime_error(std::string("ratio ") + ratio);
        all.push_back({name, c});
    };
    add("ratio4", "4");
    add("adaptive", "adaptive");
    add("coverage", "coverage");
    std::vector<Mode> out;
    for (auto& m : all)
        if (list.empty() || ("," + list + ",").find("," + m.name + ",") != std::string::npos)
            out.push_back(m);
    return out;
}

// Diagnostics (HDR_SWEEP_REGIONS): the last stitched frame's clipped pixels by the classes that see
// them, as fractions of the covered pixels, from the source frames at the LUT's contributions
// (nearest sample; the stitcher's thresholds 80 / 1015): long-only hi/lo, short-only hi/lo, both hi/lo.
std::array<double, 6> regionClipping(const test::HdrHead& head, const std::vector<ExposureClass>& cls)
{
    const auto& lut = head.lut();
    std::array<double, 6> out{};
    double covered = 0;
    const int camW = head.cameraWidth(), camH = head.cameraHeight();
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            bool has[2] = {false, false}, sat = true, low = true, any = false;
            for (int slot = 0; slot < lut.k; ++slot) {
                const auto c = lut.at(u, v, slot);
                if (c.empty() || c.weight == 0)
                    continue;
                any = true;
                has[int(cls[c.camera])] = true;
                const int x = std::clamp(int(std::lround(c.sourceX())), 0, camW - 1);
                const int y = std::clamp(int(std::lround(c.sourceY())), 0, camH - 1);
                const std::uint8_t* px = head.source(c.camera) + std::size_t(y) * head.sourceStride() + std::size_t(x) * 6;
                const unsigned code = unsigned(px[0]) | unsigned(px[1]) << 8;
                sat = sat && code >= 1015;
                low = low && code <= 80;
            }
            if (!any)
                continue;
            covered += 1;
            const int region = has[0] && has[1] ? 2 : has[1] ? 1 : 0;
            out[std::size_t(2 * region)] += sat ? 1 : 0;
            out[std::size_t(2 * region + 1)] += low ? 1 : 0;
        }
    for (auto& x : out)
        x /= std::max(covered, 1.0);
    return out;
}

double percentile(std::vector<double> v, double q)
{
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

} // namespace

int main(int argc, char** argv)
{
    int frames = 20, width = 512, nScenes = 24, seedBase = 0;
    std::string modeList;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--frames"))
            frames = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--width"))
            width = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--scenes"))
            nScenes = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--seed-base"))
            seedBase = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--modes"))
            modeList = argv[i + 1];
        else {
            std::fprintf(stderr, "usage: %s [--frames N] [--width W] [--scenes N] [--seed-base B] [--modes ratio4,adaptive,coverage]\n", argv[0]);
            return 2;
        }
    }
    const auto ms = modes(modeList);
    test::HdrHead head(8, width);
    ControllerConfig global;
    global.ae = AeMode::global;
    // Half generated, half the shared maps turned and rescaled (yaw and scale from the index).
    const char* files[] = {"city", "courtyard", "interior", "night", "studio", "sunrise"};
    std::vector<std::vector<double>> reduction(ms.size()), gain(ms.size());
    std::vector<int> meets(ms.size());
    std::printf("%-32s %-9s %11s %11s %7s %7s %6s %8s %6s\n", "scene", "mode", "glob hi/lo", "hdr hi/lo",
                "st_glob", "st_hdr", "ratio", "clip_red", "gain");
    const auto px = classCoverage(head.lut(), assignClasses(buildOverlapGraph(head.lut())).classes);
    std::printf("output pixels by class: long only %.3f, short only %.3f, both %.3f\n",
                double(px.longOnly) / double(px.total()), double(px.shortOnly) / double(px.total()),
                double(px.both) / double(px.total()));
    {
        // Where the single-class pixels are: their mean latitude (degrees, + up).
        const auto& lut = head.lut();
        const auto cls = assignClasses(buildOverlapGraph(lut)).classes;
        double sum[2] = {0, 0}, up[2] = {0, 0}, count[2] = {0, 0};
        for (int v = 0; v < lut.grid.height; ++v)
            for (int u = 0; u < lut.grid.width; ++u) {
                bool has[2] = {false, false};
                for (int slot = 0; slot < lut.k; ++slot) {
                    const auto c = lut.at(u, v, slot);
                    if (!c.empty() && c.weight > 0)
                        has[int(cls[c.camera])] = true;
                }
                for (int k = 0; k < 2; ++k)
                    if (has[k] && !has[1 - k]) {
                        const double lat = 90.0 - 180.0 * (v + 0.5) / lut.grid.height;
                        sum[k] += lat;
                        up[k] += lat > 0 ? 1 : 0;
                        count[k] += 1;
                    }
            }
        for (int k = 0; k < 2; ++k)
            std::printf("%s-only pixels: mean latitude %.1f deg, %.0f %% above the horizon\n",
                        k == 0 ? "long" : "short", sum[k] / std::max(count[k], 1.0), 100 * up[k] / std::max(count[k], 1.0));
    }
    std::vector<Scene> scenes; // alive together: the renderers key on the map's address
    scenes.reserve(std::size_t(nScenes));
    for (int s = seedBase; s < seedBase + nScenes; ++s) {
        const Scene& scene = scenes.emplace_back(
            s % 2 == 0 ? procedural(std::uint32_t(s / 2 + 1), 1024)
                       : shared(files[(s / 2) % 6], 37.0 + 71.0 * s, double((s / 2 * 5) % 7) - 3));
        head.view(scene.map);
        const auto g = head.run(global, frames);
        const double cg = g.stats.clippedHighFraction() + g.stats.clippedLowFraction();
        for (std::size_t m = 0; m < ms.size(); ++m) {
            const auto p = head.run(ms[m].config, frames);
            const double cp = p.stats.clippedHighFraction() + p.stats.clippedLowFraction();
            const double red = cg > 0 ? (1 - cp / cg) * 100 : (cp > 0 ? -100 : 100);
            const double st = p.stats.dynamicRangeStops() - g.stats.dynamicRangeStops();
            reduction[m].push_back(red);
            gain[m].push_back(st);
            meets[m] += red >= 80 && st >= 4 ? 1 : 0;
            std::printf("%-32s %-9s %5.3f/%5.3f %5.3f/%5.3f %7.2f %7.2f %6.1f %7.1f%% %+6.2f%s\n",
                        scene.name.c_str(), ms[m].name.c_str(), g.stats.clippedHighFraction(),
                        g.stats.clippedLowFraction(), p.stats.clippedHighFraction(), p.stats.clippedLowFraction(), g.stats.dynamicRangeStops(), p.stats.dynamicRangeStops(),
                        p.ratio, red, st, red >= 80 && st >= 4 ? "  ok" : "");
            if (std::getenv("HDR_SWEEP_EXPOSURES")) {
                double ts = 0, tl = 0;
                for (const auto& e : p.exposures)
                    (e.cls == ExposureClass::short_ ? ts : tl) = e.setting.total();
                std::printf("    exposures (us at unit gain): global %.0f, short %.0f, long %.0f\n",
                            g.exposures[0].setting.total(), ts, tl);
            }
            if (std::getenv("HDR_SWEEP_REGIONS")) {
                const auto r = regionClipping(head, assignClasses(buildOverlapGraph(head.lut())).classes);
                std::printf("    clipped hi/lo by region: long-only %.4f/%.4f, short-only %.4f/%.4f, both %.4f/%.4f\n",
                            r[0], r[1], r[2], r[3], r[4], r[5]);
            }
            std::fflush(stdout);
        }
    }
    std::printf("\n%d scenes from %d, %d frames, %dx%d panorama\n", nScenes, seedBase, frames, width, width / 2);
    for (std::size_t m = 0; m < ms.size(); ++m)
        std::printf("%-9s clipped reduction min/median/max %6.1f / %6.1f / %6.1f %%  stop gain %+5.2f / %+5.2f / "
                    "%+5.2f  meeting both: %d/%d (%.0f %%)\n",
                    ms[m].name.c_str(), percentile(reduction[m], 0), percentile(reduction[m], 0.5),
                    percentile(reduction[m], 1), percentile(gain[m], 0), percentile(gain[m], 0.5),
                    percentile(gain[m], 1), meets[m], nScenes, 100.0 * meets[m] / nScenes);
    return 0;
}
