// The optimized LUT builder against a straightforward reference: the same bytes.
//
// buildLut skips work that cannot change the result (rows no camera images,
// cameras whose sensor planes rule a direction out, zero-filling, libm calls
// with exact inline equivalents). This file keeps the plain per-pixel
// algorithm (every camera, every direction, Camera::project, std::sort,
// quantizeUnitySum, std::lround) and checks entry for entry, camera count for
// camera count and statistic for statistic that the two agree (with
// exactProjection), and that the default, interpolated build stays within
// its documented position error of it.
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/unity_weights.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

using namespace camhead;
using namespace camhead::lut;

namespace {

constexpr double kPi = std::numbers::pi;
const std::filesystem::path rigs = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

calib::Rig loadShipped(const char* name)
{
    auto rig = calib::loadRig(rigs / name, calib::RigFormat::camhead);
    REQUIRE(rig);
    return *rig;
}

double quantizeTo(double value, int fracBits)
{
    const double scale = double(std::uint64_t(1) << fracBits);
    return std::round(value * scale) / scale;
}

struct Reference {
    std::vector<std::uint64_t> entries;
    std::vector<std::uint32_t> pixels; // per camera
    std::vector<std::uint8_t> overlap;
    std::uint64_t uncovered = 0, contributions = 0;
    double errorMax = 0, errorMean = 0;
};

struct Candidate {
    int camera = 0;
    Eigen::Vector2d position;
    double confidence = 0, weight = 0;
};

// The builder's documented algorithm, one pixel at a time, nothing skipped.
Reference referenceBuild(const calib::Rig& rig, const PanoramaGrid& grid, const BuildOptions& o)
{
    constexpr int kMaxCandidates = 16;
    const double sigmaD = o.blend == BlendMode::gaussian ? quantizeTo(o.sigmaD, 16) : 0;
    const double threshold = o.blend == BlendMode::gaussian ? quantizeTo(o.confidenceThreshold, 16) : 0;
    const int w = grid.width(), h = grid.height(), k = o.k;
    Reference out;
    out.entries.assign(std::size_t(w) * std::size_t(h) * std::size_t(k), Contribution().pack());
    out.pixels.assign(rig.cameras.size(), 0);
    if (o.recordOverlap)
        out.overlap.assign(std::size_t(w) * std::size_t(h), 0);
    double errorSum = 0;
    auto rawWeight = [&](const calib::Camera& cam, const Candidate& c) {
        const double halfFov = cam.fovRadians / 2, focal = 0.5 * (cam.fx + cam.fy);
        switch (o.blend) {
        case BlendMode::nearest: return c.confidence;
        case BlendMode::feather: {
            const double border = std::min({c.position.x(), c.position.y(), cam.width - 1 - c.position.x(),
                                            cam.height - 1 - c.position.y()});
            const double cone = focal * (halfFov - std::acos(std::clamp(c.confidence, -1.0, 1.0)));
            return std::max(0.0, std::min(border, cone));
        }
        case BlendMode::gaussian: { // r^2 = f^2 sin^2 within 90 degrees of the axis
            const double sine2 = std::max(0.0, 1 - c.confidence * c.confidence);
            if (c.confidence >= 0)
                return -sine2 * (focal * focal / (2 * sigmaD * sigmaD));
            const double r = focal * (2 - std::sqrt(sine2));
            return -r * r / (2 * sigmaD * sigmaD);
        }
        }
        return 0.0;
    };
    for (int v = 0; v < h; ++v) {
        double rowErrorSum = 0; // the builder sums per row, then the rows in order
        for (int u = 0; u < w; ++u) {
            const Eigen::Vector3d omega = grid.direction(u, v);
            std::vector<Candidate> candidates;
            const bool rankFirst = o.blend != BlendMode::feather;
            for (std::size_t i = 0; i < rig.cameras.size() && int(candidates.size()) < kMaxCandidates; ++i) {
                const auto& cam = rig.cameras[i];
                Candidate c;
                c.camera = int(i);
                c.confidence = omega.dot(cam.opticalAxis());
                if (c.confidence <= std::cos(cam.fovRadians / 2))
                    continue;
                if (!rankFirst) {
                    const auto p = cam.project(omega);
                    if (!p || !cam.inSensor(*p))
                        continue;
                    c.position = *p;
                }
                c.weight = rawWeight(cam, c);
                candidates.push_back(c);
            }
            std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
                return a.weight != b.weight ? a.weight > b.weight : a.camera < b.camera;
            });
            if (rankFirst) {
                const std::size_t wanted = o.recordOverlap ? kMaxCandidates : o.blend == BlendMode::nearest ? 1 : std::size_t(k);
                std::vector<Candidate> seen;
                for (auto c : candidates) {
                    if (seen.size() >= wanted)
                        break;
                    const auto& cam = rig.cameras[std::size_t(c.camera)];
                    const auto p = cam.project(omega);
                    if (!p || !cam.inSensor(*p))
                        continue;
                    c.position = *p;
                    seen.push_back(c);
                }
                candidates = seen;
            }
            const std::size_t pixel = std::size_t(v) * std::size_t(w) + std::size_t(u);
            if (o.recordOverlap)
                out.overlap[pixel] = static_cast<std::uint8_t>(std::min<std::size_t>(candidates.size(), 255));
            if (candidates.empty()) {
                ++out.uncovered;
                continue;
            }
            int kept = o.blend == BlendMode::nearest ? 1 : std::min(k, int(candidates.size()));
            std::vector<double> weights(static_cast<std::size_t>(kept));
            double best = candidates[0].confidence;
            for (int j = 0; j < kept; ++j) {
                const auto& c = candidates[std::size_t(j)];
                best = std::max(best, c.confidence);
                weights[std::size_t(j)] = o.blend == BlendMode::nearest ? 1.0
                                          : o.blend == BlendMode::feather
                                              ? c.weight
                                              : std::exp(c.weight - candidates[0].weight);
            }
            if (!(weights[0] > 0)) {
                kept = 1;
                weights.assign(1, 1.0);
            }
            std::vector<std::uint32_t> q(static_cast<std::size_t>(kept));
            quantizeUnitySum(std::span<const double>(weights.data(), std::size_t(kept)),
                             Contribution::kWeightOne, q);
            int slot = 0;
            for (int j = 0; j < kept; ++j) {
                if (q[std::size_t(j)] == 0)
                    continue;
                const auto& c = candidates[std::size_t(j)];
                const auto& cam = rig.cameras[std::size_t(c.camera)];
                Contribution e;
                e.camera = static_cast<std::uint8_t>(c.camera);
                e.x = static_cast<std::uint16_t>(std::lround(c.position.x() * 16));
                e.y = static_cast<std::uint16_t>(std::lround(c.position.y() * 16));
                e.weight = static_cast<std::uint16_t>(q[std::size_t(j)]);
                e.rangeTerm = o.blend == BlendMode::gaussian && best < threshold;
                e.gain = static_cast<std::uint16_t>(std::min<long>(
                    std::lround(cam.vignettingGain(c.position) * 256), long(Contribution::kMaxGain)));
                out.entries[pixel * std::size_t(k) + std::size_t(slot++)] = e.pack();
                const double error = std::hypot(e.sourceX() - c.position.x(), e.sourceY() - c.position.y());
                out.errorMax = std::max(out.errorMax, error);
                rowErrorSum += error;
                ++out.contributions;
                ++out.pixels[std::size_t(c.camera)];
            }
        }
        errorSum += rowErrorSum;
    }
    out.errorMean = out.contributions ? errorSum / double(out.contributions) : 0;
    return out;
}

void requireSame(const calib::Rig& rig, const PanoramaGrid& grid, BuildOptions o)
{
    o.exactProjection = true;
    INFO("grid " << gridTypeName(grid.params().type) << " " << grid.width() << "x" << grid.height()
                 << ", blend " << blendModeName(o.blend) << ", K " << o.k << ", overlap "
                 << o.recordOverlap << ", threads " << o.threads);
    auto built = buildLut(rig, grid, o);
    REQUIRE(built);
    const auto ref = referenceBuild(rig, grid, o);
    REQUIRE(built->lut.entries.size() == ref.entries.size());
    std::size_t differing = 0, first = ref.entries.size();
    for (std::size_t i = 0; i < ref.entries.size(); ++i)
        if (built->lut.entries[i] != ref.entries[i]) {
            first = std::min(first, i);
            ++differing;
        }
    INFO("first differing word " << first);
    CHECK(differing == 0);
    for (std::size_t i = 0; i < rig.cameras.size(); ++i)
        CHECK(built->lut.cameras[i].pixels == ref.pixels[i]);
    CHECK(built->stats.overlap == ref.overlap);
    CHECK(built->stats.uncoveredPixels == ref.uncovered);
    CHECK(built->stats.contributions == ref.contributions);
    // The error statistics use hypot here and, in the builder, a single-precision
    // square root rounded up by 2^-20: the builder's are not below, and close.
    CHECK(built->stats.positionErrorMax >= ref.errorMax);
    CHECK(built->stats.positionErrorMax == Approx(ref.errorMax).epsilon(1e-5));
    CHECK(built->stats.positionErrorMean == Approx(ref.errorMean).epsilon(1e-5));
}

// The default build interpolates source positions along rows: against the
// reference, every stored position is within kMaxPositionError of the exact
// projection of its direction and the reported maximum error is not below the
// true one. Gaussian and nearest weights depend on omega . t alone, so they
// keep the reference's cameras, weights and range flags exactly, with
// positions and gains at most one step of u12.4 and u2.8 away; feather
// weights follow the positions, so there only the coverage must agree.
void requireClose(const calib::Rig& rig, const PanoramaGrid& grid, const BuildOptions& o)
{
    INFO("grid " << gridTypeName(grid.params().type) << " " << grid.width() << "x" << grid.height()
                 << ", blend " << blendModeName(o.blend) << ", K " << o.k);
    REQUIRE_FALSE(o.exactProjection);
    auto built = buildLut(rig, grid, o);
    REQUIRE(built);
    const auto ref = referenceBuild(rig, grid, o);
    const Lut& lut = built->lut;
    REQUIRE(lut.entries.size() == ref.entries.size());
    double trueMax = 0;
    std::size_t farOff = 0, unlike = 0;
    for (int v = 0; v < grid.height(); ++v)
        for (int u = 0; u < grid.width(); ++u)
            for (int slot = 0; slot < o.k; ++slot) {
                const std::size_t i = (std::size_t(v) * std::size_t(grid.width()) + std::size_t(u)) *
                                          std::size_t(o.k) + std::size_t(slot);
                const auto c = Contribution::unpack(lut.entries[i]);
                const auto r = Contribution::unpack(ref.entries[i]);
                if (!c.empty()) {
                    const auto exact = rig.cameras[c.camera].project(grid.direction(u, v));
                    REQUIRE(exact);
                    const double error = std::hypot(c.sourceX() - exact->x(), c.sourceY() - exact->y());
                    trueMax = std::max(trueMax, error);
                    if (!(error <= kMaxPositionError))
                        ++farOff;
                }
                if (o.blend == BlendMode::feather)
                    continue;
                const bool same = c.camera == r.camera && c.weight == r.weight && c.rangeTerm == r.rangeTerm &&
                                  std::abs(int(c.x) - int(r.x)) <= 1 && std::abs(int(c.y) - int(r.y)) <= 1 &&
                                  std::abs(int(c.gain) - int(r.gain)) <= 1;
                if (!same)
                    ++unlike;
            }
    CHECK(farOff == 0);
    CHECK(unlike == 0);
    CHECK(trueMax <= built->stats.positionErrorMax + 1e-12);
    CHECK(built->stats.positionErrorMax <= kMaxPositionError);
    CHECK(built->stats.uncoveredPixels == ref.uncovered);
    if (o.blend != BlendMode::feather) {
        CHECK(built->stats.contributions == ref.contributions);
        for (std::size_t i = 0; i < rig.cameras.size(); ++i)
            CHECK(lut.cameras[i].pixels == ref.pixels[i]);
    }
}

std::vector<PanoramaGrid> smallGrids()
{
    std::vector<PanoramaGrid> grids;
    for (auto type : {GridType::equirect, GridType::cpd, GridType::cylinder, GridType::rectilinear}) {
        auto p = PanoramaGrid::defaults(type, 181, 91);
        if (type == GridType::rectilinear) { // tilted and rolled: no row structure to lean on
            p.yaw = 0.4;
            p.pitch = 0.6;
            p.roll = 0.2;
            p.hfov = 2.2;
        }
        auto g = PanoramaGrid::create(p);
        REQUIRE(g);
        grids.push_back(*g);
    }
    // A zoomed region (refinement): part of the longitude range only.
    auto zoomed = grids[0].refined(20, 10, 120, 60, 150, 75);
    REQUIRE(zoomed);
    grids.push_back(*zoomed);
    return grids;
}

} // namespace

TEST_CASE("the builder gives the reference's bytes for the shipped rigs, every grid and blend", "[lut][reference]")
{
    for (const char* name : {"ring8-imx219.json", "hemisphere49-vga.json"}) {
        INFO(name);
        const auto rig = loadShipped(name);
        for (const auto& grid : smallGrids())
            for (auto blend : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian})
                for (int k : {1, 2, 4}) {
                    BuildOptions o;
                    o.blend = blend;
                    o.k = k;
                    o.confidenceThreshold = 0.93;
                    o.recordOverlap = k == 2;
                    o.threads = k == 4 ? 1 : 0;
                    requireSame(rig, grid, o);
                }
    }
}

TEST_CASE("interpolated source positions stay within 1/16 pixel of the exact projection", "[lut][reference]")
{
    for (const char* name : {"ring8-imx219.json", "hemisphere49-vga.json"}) {
        INFO(name);
        const auto rig = loadShipped(name);
        for (const auto& grid : smallGrids())
            for (auto blend : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian}) {
                BuildOptions o;
                o.blend = blend;
                o.k = 2;
                requireClose(rig, grid, o);
            }
    }
}

TEST_CASE("most positions of the shipped ring are interpolated", "[lut][reference]")
{
    // The interpolation is what the default build is fast by: it must not
    // silently fall back to projecting every pixel.
    auto p = PanoramaGrid::defaults(GridType::equirect, 1024, 512);
    auto grid = PanoramaGrid::create(p);
    REQUIRE(grid);
    auto built = buildLut(loadShipped("ring8-imx219.json"), *grid, {});
    REQUIRE(built);
    CHECK(built->stats.interpolatedContributions > built->stats.contributions * 9 / 10);
    BuildOptions exact;
    exact.exactProjection = true;
    auto reference = buildLut(loadShipped("ring8-imx219.json"), *grid, exact);
    REQUIRE(reference);
    CHECK(reference->stats.interpolatedContributions == 0);
}

TEST_CASE("the builder gives the reference's bytes when more than 16 cones hold a direction", "[lut][reference]")
{
    // 24 wide fisheyes on one level ring and 6 pinholes looking up: up to 20
    // cones hold a direction, so the cap of 16 ranked cameras bites.
    calib::Rig rig;
    rig.name = "crowd";
    for (int i = 0; i < 30; ++i) {
        calib::Camera c;
        c.id = "c" + std::to_string(i);
        const bool fisheye = i < 24;
        c.model = fisheye ? calib::LensModel::fisheye : calib::LensModel::pinhole;
        c.width = fisheye ? 800 : 640;
        c.height = fisheye ? 600 : 480;
        c.fx = c.fy = fisheye ? 250 : 400;
        c.cx = (c.width - 1) / 2.0 + (i % 3);
        c.cy = (c.height - 1) / 2.0 - (i % 2);
        c.distortion = fisheye ? std::array<double, 5>{0.01, -0.002, 0, 0, 0}
                               : std::array<double, 5>{-0.05, 0.01, 0.001, -0.001, 0};
        c.rotation = calib::Camera::rotationFromYawPitchRoll(
            fisheye ? i * 2 * kPi / 24 : i * kPi / 3, fisheye ? 0.1 * (i % 3) : 1.1, 0.05 * (i % 4));
        c.fovRadians = fisheye ? 200 * kPi / 180 : c.sensorFieldOfView();
        c.vignetting = {-0.2, 0.02, 0};
        rig.cameras.push_back(c);
    }
    REQUIRE(rig.validate());
    for (const auto& grid : smallGrids())
        for (auto blend : {BlendMode::nearest, BlendMode::feather, BlendMode::gaussian}) {
            BuildOptions o;
            o.blend = blend;
            o.k = 3;
            o.recordOverlap = blend != BlendMode::nearest;
            requireSame(rig, grid, o);
        }
}

TEST_CASE("the builder gives the reference's bytes for a lens that folds back inside its cone", "[lut][reference]")
{
    // A strong negative k1 turns the pinhole radius back inside the cone: the
    // sensor planes must stay off and leave the projection to decide.
    auto rig = loadShipped("hemisphere49-vga.json");
    for (auto& c : rig.cameras)
        c.distortion = {-0.9, 0.0, 0.0, 0.0, 0.0};
    BuildOptions o;
    o.blend = BlendMode::feather;
    requireSame(rig, smallGrids()[1], o);
    requireClose(rig, smallGrids()[1], o); // where the lens folds, nodes fail: exact there
}
