// HDR pairs against one global exposure on the shared HDR maps: clipped pixels and captured dynamic range.
#include "hdr_head.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace camhead;
using namespace camhead::exposure;

namespace {

// The scene's own range on a 256 x 128 grid of the map's luminance
// (box-filtered, about what the 1/8-scale cameras and the panorama
// resolve): log2(brightest / darkest non-zero cell) and log2 of the
// 99.9th over the 0.1th percentile (without the sun's few cells).
struct SceneRange {
    double stops = 0, innerStops = 0;
};

SceneRange sceneRange(const hal::emu::RadianceMap& map)
{
    constexpr int W = 256, H = 128;
    std::vector<double> cells;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            double sum = 0;
            int n = 0;
            for (int v = y * map.height() / H; v < (y + 1) * map.height() / H; ++v)
                for (int u = x * map.width() / W; u < (x + 1) * map.width() / W; ++u, ++n) {
                    const auto r = map.sampleMap(u + 0.5, v + 0.5);
                    sum += 0.2126 * r.r + 0.7152 * r.g + 0.0722 * r.b;
                }
            if (sum > 0)
                cells.push_back(sum / std::max(n, 1));
        }
    if (cells.size() < 2)
        return {};
    std::sort(cells.begin(), cells.end());
    auto at = [&](double q) { return cells[std::min(cells.size() - 1, std::size_t(q * double(cells.size())))]; };
    return {std::log2(cells.back() / cells.front()), std::log2(at(0.999) / at(0.001))};
}

} // namespace

TEST_CASE("HDR pairs clip less and capture more stops than one global exposure", "[exposure][hdr][data]")
{
    test::HdrHead head;
    ControllerConfig global;
    global.ae = AeMode::global;
    ControllerConfig pairs;
    pairs.ae = AeMode::global;
    pairs.hdr = HdrMode::pairs;
    pairs.hdrRatio = 0; // adaptive
    pairs.maxAdaptiveRatio = 32;
    double clippedGlobal = 0, clippedPairs = 0, stopsGlobal = 0, stopsPairs = 0;
    std::vector<hal::emu::RadianceMap> maps; // alive together: the renderers key on the map
    maps.reserve(6);
    for (const char* name : {"city", "courtyard", "interior", "night", "studio", "sunrise"}) {
        const auto& map = maps.emplace_back(test::loadHdrMap(name));
        head.view(map);
        const SceneRange scene = sceneRange(map);
        const auto g = head.run(global, 12);
        const auto p = head.run(pairs, 12);
        const double cg = g.stats.clippedHighFraction() + g.stats.clippedLowFraction();
        const double cp = p.stats.clippedHighFraction() + p.stats.clippedLowFraction();
        WARN(name << ": clipped high/low global " << g.stats.clippedHighFraction() << "/"
                  << g.stats.clippedLowFraction() << ", pairs " << p.stats.clippedHighFraction()
                  << "/" << p.stats.clippedLowFraction() << " (ratio " << p.ratio
                  << "); dynamic range global " << g.stats.dynamicRangeStops() << " stops, pairs "
                  << p.stats.dynamicRangeStops() << "; scene " << scene.stops << " stops ("
                  << scene.innerStops << " from the 0.1th to the 99.9th percentile)");
        CHECK(g.stats.covered > 0);
        // The merged panorama is an image, not a constant.
        const std::uint8_t* fb = head.framebuffer();
        const auto [lo, hi] = std::minmax_element(fb, fb + 256 * 3 * 64);
        CHECK(int(*hi) - int(*lo) > 64);
        CHECK(p.stats.covered == g.stats.covered);
        CHECK(cp < 0.5 * cg);
        // Issue 6's +4 stops on every map: the global exposure captures the
        // sensor's range (5.8 stops between the noise floor and saturation),
        // every map's scene spans more than 13, so the pair can add the
        // ratio's stops (32: 5) on each.
        CHECK(scene.stops > g.stats.dynamicRangeStops() + 4);
        CHECK(p.stats.dynamicRangeStops() >= g.stats.dynamicRangeStops() + 4);
        clippedGlobal += cg;
        clippedPairs += cp;
        stopsGlobal += g.stats.dynamicRangeStops();
        stopsPairs += p.stats.dynamicRangeStops();
    }
    WARN("all maps: clipped " << clippedGlobal / 6 << " -> " << clippedPairs / 6 << " ("
                              << (1 - clippedPairs / clippedGlobal) * 100 << "% fewer), dynamic range "
                              << stopsGlobal / 6 << " -> " << stopsPairs / 6 << " stops");
    // Issue goals over the maps: clipped pixels -80%, +4 stops.
    CHECK(clippedPairs <= 0.2 * clippedGlobal);
    CHECK(stopsPairs / 6 >= stopsGlobal / 6 + 4);
}
