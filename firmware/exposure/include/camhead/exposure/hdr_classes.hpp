// HDR exposure classes: the LUT's camera overlap graph and its long/short 2-colouring.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/lut/lut.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::exposure {

enum class ExposureClass : std::uint8_t { long_ = 0, short_ = 1 };

std::string_view exposureClassName(ExposureClass c); // "long" / "short"

// Cameras as nodes, an edge between two cameras that contribute (non-zero
// weight) to the same output pixels, weighted by the number of those pixels.
struct OverlapGraph {
    struct Edge {
        int a = 0, b = 0; // a < b
        std::uint64_t pixels = 0;
    };
    int cameras = 0;
    std::vector<Edge> edges; // sorted by (a, b)
    std::uint64_t totalWeight() const;
};

OverlapGraph buildOverlapGraph(const lut::Lut& lut);
// From explicit edges (tests, rigs without a LUT); errors name the bad edge.
Result<OverlapGraph> makeOverlapGraph(int cameras, std::vector<OverlapGraph::Edge> edges);

// An assignment of exposure classes and what it leaves out.
struct ClassAssignment {
    std::vector<ExposureClass> classes; // per camera
    bool bipartite = false;             // every overlap sees both classes
    bool exact = false;                 // proven optimal (bipartite or exhaustive search)
    std::uint64_t coveredWeight = 0;    // overlap pixels between different classes
    std::uint64_t totalWeight = 0;
    std::vector<OverlapGraph::Edge> sameClassEdges; // overlaps seeing one class, heaviest first
    double coveredFraction() const
    {
        return totalWeight ? double(coveredWeight) / double(totalWeight) : 1.0;
    }
    std::string describe() const; // one line for logs and reports
};

// Weighted 2-colouring: maximises the overlap pixels seen by both classes
// (a maximum cut). Bipartite graphs get a proper colouring; otherwise
// exhaustive search up to 22 cameras and, beyond, the best of deterministic
// multi-start single-flip local searches. Camera 0 is always long;
// deterministic for a graph.
ClassAssignment assignClasses(const OverlapGraph& graph);

// Output pixels of `lut` by the classes among their contributions.
struct ClassCoverage {
    std::uint64_t longOnly = 0, shortOnly = 0, both = 0;
    std::uint64_t total() const { return longOnly + shortOnly + both; }
};
ClassCoverage classCoverage(const lut::Lut& lut, const std::vector<ExposureClass>& classes);

// Output pixels of `lut` whose contributions include both classes.
std::uint64_t hdrCoveredPixels(const lut::Lut& lut, const std::vector<ExposureClass>& classes);

} // namespace camhead::exposure
