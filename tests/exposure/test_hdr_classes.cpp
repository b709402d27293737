// HDR exposure classes: overlap graphs from LUTs, 2-colouring of even and odd rings, the 49-camera hemisphere.
#include "camhead/calib/rig_import.hpp"
#include "camhead/exposure/hdr_classes.hpp"
#include "camhead/lut/lut_builder.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>

using namespace camhead;
using namespace camhead::exposure;

namespace {

const std::filesystem::path rigs = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

OverlapGraph ring(int n, std::vector<std::uint64_t> weights)
{
    std::vector<OverlapGraph::Edge> edges;
    for (int i = 0; i < n; ++i)
        edges.push_back({i, (i + 1) % n, weights[std::size_t(i)]});
    auto g = makeOverlapGraph(n, edges);
    REQUIRE(g);
    return *g;
}

lut::Lut buildSmallLut(const char* rigFile, int width, int height, int k)
{
    auto rig = calib::loadRig(rigs / rigFile, calib::RigFormat::camhead);
    REQUIRE(rig);
    auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, width, height));
    REQUIRE(grid);
    lut::BuildOptions options;
    options.blend = lut::BlendMode::feather;
    options.k = k;
    auto built = lut::buildLut(*rig, *grid, options);
    REQUIRE(built);
    return std::move(built->lut);
}

// Best cut by brute force, for checking.
std::uint64_t bruteForceBest(const OverlapGraph& g)
{
    std::uint64_t best = 0;
    for (std::uint64_t m = 0; m < (std::uint64_t(1) << g.cameras); ++m) {
        std::uint64_t cut = 0;
        for (const auto& e : g.edges)
            cut += ((m >> e.a) ^ (m >> e.b)) & 1 ? e.pixels : 0;
        best = std::max(best, cut);
    }
    return best;
}

} // namespace

TEST_CASE("even ring: alternating classes, every overlap sees both", "[exposure][hdr]")
{
    const auto g = ring(8, {5, 7, 5, 9, 5, 6, 5, 8});
    const auto a = assignClasses(g);
    CHECK(a.bipartite);
    CHECK(a.exact);
    CHECK(a.coveredWeight == a.totalWeight);
    CHECK(a.sameClassEdges.empty());
    CHECK(a.classes[0] == ExposureClass::long_);
    for (int i = 0; i < 8; ++i)
        CHECK(a.classes[std::size_t(i)] != a.classes[std::size_t((i + 1) % 8)]);
}

TEST_CASE("odd ring: the lightest overlap is the one left single-class, and reported",
          "[exposure][hdr]")
{
    const auto g = ring(7, {50, 40, 60, 12, 70, 45, 55});
    const auto a = assignClasses(g);
    CHECK_FALSE(a.bipartite);
    CHECK(a.exact);
    REQUIRE(a.sameClassEdges.size() == 1);
    CHECK(a.sameClassEdges[0].a == 3);
    CHECK(a.sameClassEdges[0].b == 4);
    CHECK(a.coveredWeight == a.totalWeight - 12);
    CHECK(a.coveredWeight == bruteForceBest(g));
    CHECK(a.describe().find("3-4 (12 px)") != std::string::npos);
}

TEST_CASE("odd graphs: exhaustive search matches brute force", "[exposure][hdr]")
{
    // A wheel-like graph with triangles (not bipartite).
    std::vector<OverlapGraph::Edge> edges;
    for (int i = 0; i < 9; ++i) {
        edges.push_back({i, (i + 1) % 9, std::uint64_t(10 + (i * 37) % 23)});
        edges.push_back({i, (i + 2) % 9, std::uint64_t(3 + (i * 11) % 7)});
    }
    auto g = makeOverlapGraph(9, edges);
    REQUIRE(g);
    const auto a = assignClasses(*g);
    CHECK(a.coveredWeight == bruteForceBest(*g));
}

TEST_CASE("overlap graph errors name the edge", "[exposure][hdr]")
{
    auto bad = makeOverlapGraph(4, {{0, 4, 3}});
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("edge 0-4") != std::string::npos);
    auto twice = makeOverlapGraph(4, {{0, 1, 3}, {1, 0, 2}});
    REQUIRE_FALSE(twice);
    CHECK(twice.error().message().find("twice") != std::string::npos);
}

TEST_CASE("ring8 LUT: the overlap graph is the ring and pairs cover every overlap pixel",
          "[exposure][hdr]")
{
    const auto lut = buildSmallLut("ring8-imx219.json", 256, 128, 2);
    const auto g = buildOverlapGraph(lut);
    CHECK(g.cameras == 8);
    REQUIRE(g.edges.size() == 8);
    for (const auto& e : g.edges) {
        CHECK((e.b - e.a == 1 || (e.a == 0 && e.b == 7)));
        CHECK(e.pixels > 0);
    }
    const auto a = assignClasses(g);
    CHECK(a.bipartite);
    CHECK(hdrCoveredPixels(lut, a.classes) == g.totalWeight());
    // One class everywhere covers nothing.
    CHECK(hdrCoveredPixels(lut, std::vector<ExposureClass>(8, ExposureClass::long_)) == 0);
}

TEST_CASE("hemisphere49 LUT: odd cycles, a local optimum with most overlaps covered",
          "[exposure][hdr]")
{
    const auto lut = buildSmallLut("hemisphere49-vga.json", 256, 128, 3);
    const auto g = buildOverlapGraph(lut);
    REQUIRE(g.cameras == 49);
    const auto a = assignClasses(g);
    INFO(a.describe());
    CHECK_FALSE(a.bipartite); // triangles of neighbouring cameras
    CHECK_FALSE(a.sameClassEdges.empty());
    CHECK(a.coveredFraction() > 0.6);
    // No single camera flip improves the assignment.
    for (int c = 0; c < g.cameras; ++c) {
        auto flipped = a.classes;
        flipped[std::size_t(c)] = flipped[std::size_t(c)] == ExposureClass::long_ ? ExposureClass::short_
                                                                                 : ExposureClass::long_;
        std::uint64_t cut = 0;
        for (const auto& e : g.edges)
            cut += flipped[std::size_t(e.a)] != flipped[std::size_t(e.b)] ? e.pixels : 0;
        CHECK(cut <= a.coveredWeight);
    }
    // At least as good as the best of many random assignments.
    std::uint64_t state = 12345, bestRandom = 0;
    for (int trial = 0; trial < 500; ++trial) {
        std::vector<ExposureClass> random(49);
        for (auto& c : random) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            c = state >> 63 ? ExposureClass::short_ : ExposureClass::long_;
        }
        std::uint64_t cut = 0;
        for (const auto& e : g.edges)
            cut += random[std::size_t(e.a)] != random[std::size_t(e.b)] ? e.pixels : 0;
        bestRandom = std::max(bestRandom, cut);
    }
    CHECK(a.coveredWeight > bestRandom);
    CHECK(hdrCoveredPixels(lut, a.classes) > 0);
    // Deterministic.
    CHECK(assignClasses(g).classes == a.classes);
}
