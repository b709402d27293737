// Overlap graph from LUT entries; weighted 2-colouring (bipartite BFS, exhaustive or local-search max cut).
#include "camhead/exposure/hdr_classes.hpp"

#include <algorithm>
#include <bit>
#include <map>
#include <queue>
#include <sstream>

namespace camhead::exposure {

std::string_view exposureClassName(ExposureClass c)
{
    return c == ExposureClass::long_ ? "long" : "short";
}

std::uint64_t OverlapGraph::totalWeight() const
{
    std::uint64_t w = 0;
    for (const auto& e : edges)
        w += e.pixels;
    return w;
}

OverlapGraph buildOverlapGraph(const lut::Lut& lut)
{
    OverlapGraph graph;
    graph.cameras = int(lut.cameras.size());
    std::map<std::pair<int, int>, std::uint64_t> weights;
    const std::size_t k = std::size_t(lut.k);
    std::vector<int> seen;
    for (std::size_t p = 0; p < lut.pixelCount(); ++p) {
        seen.clear();
        for (std::size_t s = 0; s < k; ++s) {
            const auto c = lut::Contribution::unpack(lut.entries[p * k + s]);
            if (!c.empty() && c.weight > 0 &&
                std::find(seen.begin(), seen.end(), int(c.camera)) == seen.end())
                seen.push_back(int(c.camera));
        }
        for (std::size_t i = 0; i < seen.size(); ++i)
            for (std::size_t j = i + 1; j < seen.size(); ++j)
                ++weights[{std::min(seen[i], seen[j]), std::max(seen[i], seen[j])}];
    }
    for (const auto& [key, pixels] : weights)
        graph.edges.push_back({key.first, key.second, pixels});
    return graph;
}

Result<OverlapGraph> makeOverlapGraph(int cameras, std::vector<OverlapGraph::Edge> edges)
{
    if (cameras < 1 || cameras > 63)
        return fail(Errc::invalid_argument,
                    "overlap graph: " + std::to_string(cameras) + " cameras (1..63)");
    for (auto& e : edges) {
        if (e.a > e.b)
            std::swap(e.a, e.b);
        if (e.a < 0 || e.b >= cameras || e.a == e.b)
            return fail(Errc::invalid_argument, "overlap graph: edge " + std::to_string(e.a) +
                                                    "-" + std::to_string(e.b) +
                                                    " does not join two of " +
                                                    std::to_string(cameras) + " cameras");
    }
    std::sort(edges.begin(), edges.end(),
              [](const auto& x, const auto& y) { return std::pair(x.a, x.b) < std::pair(y.a, y.b); });
    for (std::size_t i = 1; i < edges.size(); ++i)
        if (edges[i].a == edges[i - 1].a && edges[i].b == edges[i - 1].b)
            return fail(Errc::invalid_argument, "overlap graph: edge " + std::to_string(edges[i].a) +
                                                    "-" + std::to_string(edges[i].b) + " given twice");
    OverlapGraph g;
    g.cameras = cameras;
    g.edges = std::move(edges);
    return g;
}

namespace {

std::uint64_t cutWeight(const OverlapGraph& g, const std::vector<ExposureClass>& classes)
{
    std::uint64_t w = 0;
    for (const auto& e : g.edges)
        if (classes[std::size_t(e.a)] != classes[std::size_t(e.b)])
            w += e.pixels;
    return w;
}

// Proper 2-colouring by BFS per component; false on an odd cycle.
bool bipartiteColouring(const OverlapGraph& g, std::vector<ExposureClass>& classes)
{
    const auto n = std::size_t(g.cameras);
    std::vector<std::vector<int>> adj(n);
    for (const auto& e : g.edges) {
        adj[std::size_t(e.a)].push_back(e.b);
        adj[std::size_t(e.b)].push_back(e.a);
    }
    std::vector<int> colour(n, -1);
    for (std::size_t start = 0; start < n; ++start) {
        if (colour[start] >= 0)
            continue;
        colour[start] = 0;
        std::queue<int> q;
        q.push(int(start));
        while (!q.empty()) {
            const auto u = std::size_t(q.front());
            q.pop();
            for (int v : adj[u]) {
                if (colour[std::size_t(v)] < 0) {
                    colour[std::size_t(v)] = 1 - colour[u];
                    q.push(v);
                } else if (colour[std::size_t(v)] == colour[u]) {
                    return false;
                }
            }
        }
    }
    classes.resize(n);
    for (std::size_t i = 0; i < n; ++i)
        classes[i] = colour[i] ? ExposureClass::short_ : ExposureClass::long_;
    return true;
}

using Adjacency = std::vector<std::vector<std::pair<int, std::int64_t>>>;

Adjacency weightedAdjacency(const OverlapGraph& g)
{
    Adjacency adj(std::size_t(g.cameras));
    for (const auto& e : g.edges) {
        adj[std::size_t(e.a)].push_back({e.b, std::int64_t(e.pixels)});
        adj[std::size_t(e.b)].push_back({e.a, std::int64_t(e.pixels)});
    }
    return adj;
}

std::vector<ExposureClass> fromMask(std::uint64_t mask, std::size_t n)
{
    std::vector<ExposureClass> c(n);
    for (std::size_t i = 0; i < n; ++i)
        c[i] = mask >> i & 1 ? ExposureClass::short_ : ExposureClass::long_;
    return c;
}

// Exhaustive: camera 0 fixed long, 2^(n-1) assignments by Gray code with an
// incremental cut value.
std::vector<ExposureClass> exhaustive(const OverlapGraph& g)
{
    const auto n = std::size_t(g.cameras);
    const auto adj = weightedAdjacency(g);
    std::uint64_t mask = 0, bestMask = 0;
    std::int64_t cut = 0, best = 0;
    const std::uint64_t steps = n > 1 ? std::uint64_t(1) << (n - 1) : 1;
    for (std::uint64_t i = 1; i < steps; ++i) {
        const auto bit = std::size_t(std::countr_zero(i)) + 1; // flip camera bit (never 0)
        const bool was = mask >> bit & 1;
        for (const auto& [v, w] : adj[bit]) {
            const bool other = mask >> std::size_t(v) & 1;
            cut += (was == other) ? w : -w; // equal before: becomes cut
        }
        mask ^= std::uint64_t(1) << bit;
        if (cut > best) {
            best = cut;
            bestMask = mask;
        }
    }
    return fromMask(bestMask, n);
}

// Single-flip local search from several deterministic starts.
std::vector<ExposureClass> localSearch(const OverlapGraph& g)
{
    const auto n = std::size_t(g.cameras);
    const auto adj = weightedAdjacency(g);
    std::vector<ExposureClass> best;
    std::uint64_t bestCut = 0;
    std::uint64_t state = 0x9e3779b97f4a7c15ull;
    for (int start = 0; start < 64; ++start) {
        std::vector<ExposureClass> c(n);
        for (std::size_t i = 0; i < n; ++i) {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            c[i] = start == 0 ? (i % 2 ? ExposureClass::short_ : ExposureClass::long_)
                              : (state & 1 ? ExposureClass::short_ : ExposureClass::long_);
        }
        for (bool improved = true; improved;) {
            improved = false;
            for (std::size_t u = 0; u < n; ++u) {
                std::int64_t gain = 0; // cut change when u flips
                for (const auto& [v, w] : adj[u])
                    gain += c[u] == c[std::size_t(v)] ? w : -w;
                if (gain > 0) {
                    c[u] = c[u] == ExposureClass::long_ ? ExposureClass::short_ : ExposureClass::long_;
                    improved = true;
                }
            }
        }
        const std::uint64_t cut = cutWeight(g, c);
        if (best.empty() || cut > bestCut) {
            best = c;
            bestCut = cut;
        }
    }
    if (!best.empty() && best[0] == ExposureClass::short_)
        for (auto& c : best)
            c = c == ExposureClass::long_ ? ExposureClass::short_ : ExposureClass::long_;
    return best;
}

} // namespace

std::string ClassAssignment::describe() const
{
    std::ostringstream out;
    out << (bipartite ? "bipartite" : exact ? "odd cycles, optimal" : "odd cycles, local optimum")
        << ": " << coveredWeight << " of " << totalWeight << " overlap pixels see both classes ("
        << coveredFraction() * 100 << "%)";
    if (!sameClassEdges.empty()) {
        out << "; single-class overlaps";
        const std::size_t shown = std::min<std::size_t>(sameClassEdges.size(), 8);
        for (std::size_t i = 0; i < shown; ++i)
            out << ' ' << sameClassEdges[i].a << '-' << sameClassEdges[i].b << " ("
                << sameClassEdges[i].pixels << " px)";
        if (shown < sameClassEdges.size())
            out << " and " << sameClassEdges.size() - shown << " more";
    }
    return out.str();
}

ClassAssignment assignClasses(const OverlapGraph& g)
{
    ClassAssignment a;
    a.totalWeight = g.totalWeight();
    if (bipartiteColouring(g, a.classes)) {
        a.bipartite = a.exact = true;
    } else if (g.cameras <= 22) {
        a.classes = exhaustive(g);
        a.exact = true;
    } else {
        a.classes = localSearch(g);
    }
    a.coveredWeight = cutWeight(g, a.classes);
    for (const auto& e : g.edges)
        if (a.classes[std::size_t(e.a)] == a.classes[std::size_t(e.b)])
            a.sameClassEdges.push_back(e);
    std::stable_sort(a.sameClassEdges.begin(), a.sameClassEdges.end(),
                     [](const auto& x, const auto& y) { return x.pixels > y.pixels; });
    return a;
}

ClassCoverage classCoverage(const lut::Lut& lut, const std::vector<ExposureClass>& classes)
{
    ClassCoverage out;
    const std::size_t k = std::size_t(lut.k);
    for (std::size_t p = 0; p < lut.pixelCount(); ++p) {
        bool hasLong = false, hasShort = false;
        for (std::size_t s = 0; s < k; ++s) {
            const auto c = lut::Contribution::unpack(lut.entries[p * k + s]);
            if (c.empty() || c.weight == 0 || c.camera >= classes.size())
                continue;
            (classes[c.camera] == ExposureClass::long_ ? hasLong : hasShort) = true;
        }
        out.both += hasLong && hasShort ? 1 : 0;
        out.longOnly += hasLong && !hasShort ? 1 : 0;
        out.shortOnly += hasShort && !hasLong ? 1 : 0;
    }
    return out;
}

std::uint64_t hdrCoveredPixels(const lut::Lut& lut, const std::vector<ExposureClass>& classes)
{
    return classCoverage(lut, classes).both;
}

} // namespace camhead::exposure
