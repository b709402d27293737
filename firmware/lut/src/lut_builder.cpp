// LUT builder: per output direction, the cameras that see it, their source positions and weights.
#include "camhead/lut/lut_builder.hpp"

#include "camhead/lut/unity_weights.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

namespace camhead::lut {

namespace {

constexpr int kMaxCandidates = 16; // cameras seeing one direction that we rank
constexpr int kMaxK = 4;           // the format's ceiling
constexpr double kSourceLimit = double(Contribution::kMaxPosition) / (1 << Contribution::kPositionFracBits);

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A half-space omega . normal <= limit that holds every direction a camera
// images inside its sensor: a cheap test that rejects, before any projection,
// the directions of its field-of-view cone that fall off the sensor rectangle
// (most of the cone of a fisheye whose circle is wider than its sensor).
struct SensorPlane {
    double nx = 0, ny = 0, nz = 0;
    double limit = kInfinity;
};

// What the inner loop needs of a camera, precomputed.
struct CameraTerms {
    const calib::Camera* camera = nullptr;
    Eigen::Vector3d axis;
    double cosHalfFov = 0;
    double sinHalfFov = 0;
    double halfFov = 0;
    double focal = 0;
    double gaussianScale = 0; // focal^2 / (2 sigma_d^2)
    // The last pixel centre, less and plus kBorderMargin.
    double innerRight = 0, innerBottom = 0, outerRight = 0, outerBottom = 0;
    std::array<SensorPlane, 4> planes{}; // image right, left, down, up; limit infinite: no bound
};

// Whether the radial mapping of the lens is strictly increasing over the
// field-of-view cone: then projection is one-to-one there and the sensor's
// border bounds what the camera images (see sensorPlanes).
bool monotonicOverCone(const calib::Camera& camera, double halfFov)
{
    constexpr int kSteps = 4096;
    const auto& d = camera.distortion;
    if (camera.model == calib::LensModel::pinhole) {
        const double rMax = std::tan(std::min(halfFov, std::numbers::pi / 2 * 0.999));
        for (int i = 0; i <= kSteps; ++i) {
            const double r = rMax * i / kSteps, r2 = r * r;
            if (!(1 + 3 * d[0] * r2 + 5 * d[1] * r2 * r2 + 7 * d[4] * r2 * r2 * r2 > 0))
                return false;
        }
        return true;
    }
    const double k3 = camera.model == calib::LensModel::ftheta ? 0 : d[2];
    const double k4 = camera.model == calib::LensModel::ftheta ? 0 : d[3];
    for (int i = 0; i <= kSteps; ++i) {
        const double t = halfFov * i / kSteps, t2 = t * t;
        if (!(1 + 3 * d[0] * t2 + 5 * d[1] * t2 * t2 + 7 * k3 * t2 * t2 * t2 +
                  9 * k4 * t2 * t2 * t2 * t2 > 0))
            return false;
    }
    return true;
}

// The camera-frame functionals x, -x, y, -y of the unit ray, bounded over what
// the camera images inside its sensor and its cone. That set's boundary lies
// on the image of the sensor border or on the cone's rim, and a linear
// function on the sphere peaks inside a region only at its own direction, so
// the maximum is over those two curves (sampled finer than a pixel, plus a
// margin of a few sample steps) unless the direction itself is imaged. Any
// doubt (a lens that folds back, a poor round trip) leaves the plane off:
// the planes only skip projections that would fail, they never change a LUT.
std::array<SensorPlane, 4> sensorPlanes(const calib::Camera& camera, double halfFov)
{
    std::array<SensorPlane, 4> planes{};
    if (!monotonicOverCone(camera, halfFov))
        return planes;
    const std::array<Eigen::Vector3d, 4> functionals{
        Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
        -Eigen::Vector3d::UnitY()};
    std::array<double, 4> best;
    best.fill(-kInfinity);
    double step = 0; // the widest angle between neighbouring samples
    bool trusted = true;
    auto take = [&](const Eigen::Vector3d& ray) {
        for (std::size_t j = 0; j < 4; ++j)
            best[j] = std::max(best[j], ray.dot(functionals[j]));
    };
    // The sensor border, every few pixels: the margin below covers what lies
    // between two samples (a smooth lens bends the border far less than that).
    constexpr double kBorderStep = 8; // pixels
    const double w = camera.width - 1, h = camera.height - 1;
    const std::array<std::array<double, 4>, 4> edges{{{0, 0, w, 0}, {w, 0, w, h}, {w, h, 0, h}, {0, h, 0, 0}}};
    for (const auto& e : edges) {
        const int n = std::max(4, int(std::ceil(std::max(std::abs(e[2] - e[0]), std::abs(e[3] - e[1])) / kBorderStep)));
        Eigen::Vector3d previous = camera.unprojectCameraFrame(Eigen::Vector2d(e[0], e[1]));
        for (int i = 0; i <= n; ++i) {
            const double f = double(i) / n;
            const Eigen::Vector2d pixel(e[0] + (e[2] - e[0]) * f, e[1] + (e[3] - e[1]) * f);
            const Eigen::Vector3d ray = camera.unprojectCameraFrame(pixel);
            const auto back = camera.projectCameraFrame(ray);
            if (!ray.allFinite() || !back || (*back - pixel).norm() > 1e-3)
                trusted = false;
            step = std::max(step, (ray - previous).norm());
            previous = ray;
            take(ray);
        }
    }
    // The cone's rim where it crosses the sensor.
    constexpr int rimSamples = 1024;
    const double rimStep = 2 * std::numbers::pi * std::sin(halfFov) / rimSamples;
    for (int i = 0; i < rimSamples; ++i) {
        const double psi = 2 * std::numbers::pi * i / rimSamples;
        const Eigen::Vector3d ray(std::sin(halfFov) * std::cos(psi), std::sin(halfFov) * std::sin(psi),
                                  std::cos(halfFov));
        if (const auto pixel = camera.projectCameraFrame(ray); pixel && camera.inSensor(*pixel)) {
            step = std::max(step, rimStep);
            take(ray);
        }
    }
    if (!trusted || !(step < 0.05))
        return planes;
    const Eigen::Matrix3d& r = camera.rotation;
    for (std::size_t j = 0; j < 4; ++j) {
        const Eigen::Vector3d normal = r * functionals[j];
        planes[j] = {normal.x(), normal.y(), normal.z(), best[j] + 4 * step + 1e-9};
        // The functional's own direction imaged: the bound is 1, no use.
        if (const auto pixel = camera.projectCameraFrame(functionals[j]);
            (pixel && camera.inSensor(*pixel) && functionals[j].z() > std::cos(halfFov)) ||
            planes[j].limit >= 1)
            planes[j].limit = kInfinity;
    }
    return planes;
}


// quantizeUnitySum for two weights, the first positive, inlined: the same
// operations in the same order, so the same result.
void quantizePair(double w0, double w1, std::array<std::uint32_t, kMaxK>& quantized)
{
    constexpr double unity = Contribution::kWeightOne;
    const double a = std::max(w0, 0.0), b = std::max(w1, 0.0);
    const double sum = 0.0 + a + b;
    const double scale = unity / sum;
    const double exact0 = a * scale, exact1 = b * scale;
    const double floor0 = double(static_cast<std::uint32_t>(exact0));
    const double floor1 = double(static_cast<std::uint32_t>(exact1));
    quantized[0] = static_cast<std::uint32_t>(floor0);
    quantized[1] = static_cast<std::uint32_t>(floor1);
    double remainder0 = exact0 - floor0, remainder1 = exact1 - floor1;
    const std::uint32_t floors = quantized[0] + quantized[1];
    if (floors + 1 == Contribution::kWeightOne) { // the usual case, without a branch to mispredict
        const std::uint32_t toSecond = remainder1 > remainder0 ? 1 : 0;
        quantized[1] += toSecond;
        quantized[0] += 1 - toSecond;
        return;
    }
    for (std::uint32_t total = floors; total < Contribution::kWeightOne; ++total) {
        if (remainder1 > remainder0) {
            ++quantized[1];
            remainder1 = -1;
        } else {
            ++quantized[0];
            remainder0 = -1;
        }
    }
}

// std::lround for the non-negative, moderate values stored here (positions
// times 16, gains times 256), without the libm call: identical results.
long roundHalfAway(double value)
{
    const long whole = static_cast<long>(value);
    return value - double(whole) >= 0.5 ? whole + 1 : whole;
}

struct Candidate {
    int camera = 0;
    Eigen::Vector2d position;
    double confidence = 0; // omega . t
    double weight = 0;     // raw, before normalization
    double bound = 0;      // estimated interpolation error of position (0: exact)
    double gain = 0;       // vignetting gain at position, when interpolated
    bool interpolated = false;
};

// The cubic through four nodes at -1, 0, 1, 2 (Lagrange), evaluated at t = j / step.
struct CubicWeights {
    std::array<std::array<double, 4>, kInterpolationStep> at{};
    constexpr CubicWeights()
    {
        for (int j = 0; j < kInterpolationStep; ++j) {
            const double t = double(j) / kInterpolationStep;
            at[std::size_t(j)] = {-t * (t - 1) * (t - 2) / 6, (t + 1) * (t - 1) * (t - 2) / 2,
                                  -(t + 1) * t * (t - 2) / 2, (t + 1) * t * (t - 1) / 6};
        }
    }
};
constexpr CubicWeights kCubic;
static_assert(kInterpolationStep % 2 == 0, "the midpoint check needs a whole midpoint column");

// One worker's interpolation state for the row it builds, per camera: the
// exact projections at the segment nodes (column (i - 1) * step for node i)
// and each segment's verdict. Filled lazily: only what the row asks for.
struct RowScratch {
    enum : std::uint8_t { unknown = 0, valid = 1, invalid = 2 };     // nodes
    enum : std::uint8_t { undecided = 0, interpolated = 1, exact = 2 }; // segments
    // An interpolated segment's four nodes, side by side for the inner loop.
    struct Fit {
        std::array<double, 4> x, y, gain;
        double bound; // twice the midpoint error
    };
    std::vector<double> nodeX, nodeY, nodeGain;
    std::vector<std::uint8_t> nodeState, segmentState;
    std::vector<Fit> fits;
};

double quantizeTo(double value, int fracBits)
{
    const double scale = double(std::uint64_t(1) << fracBits);
    return std::round(value * scale) / scale;
}

// Per-row results, merged in row order so that the statistics are deterministic too.
struct RowStats {
    std::uint32_t uncovered = 0;
    std::uint32_t contributions = 0;
    std::uint32_t interpolated = 0;
    std::uint32_t clampedGains = 0;
    double errorMax = 0;
    double errorSum = 0;
};

class Builder {
public:
    // sigmaD and confidenceThreshold as the header records them.
    Builder(const calib::Rig& rig, const PanoramaGrid& grid, const BuildOptions& options,
            double sigmaD, double confidenceThreshold, BuildResult& result)
        : sigmaD_(sigmaD), confidenceThreshold_(confidenceThreshold), grid_(grid),
          options_(options), result_(result)
    {
        for (const auto& camera : rig.cameras) {
            CameraTerms terms;
            terms.camera = &camera;
            terms.axis = camera.opticalAxis();
            terms.halfFov = camera.fovRadians / 2;
            terms.cosHalfFov = std::cos(terms.halfFov);
            terms.sinHalfFov = std::sin(terms.halfFov);
            terms.focal = 0.5 * (camera.fx + camera.fy);
            terms.gaussianScale = sigmaD > 0 ? terms.focal * terms.focal / (2 * sigmaD * sigmaD) : 0;
            terms.innerRight = camera.width - 1 - kBorderMargin;
            terms.innerBottom = camera.height - 1 - kBorderMargin;
            terms.outerRight = camera.width - 1 + kBorderMargin;
            terms.outerBottom = camera.height - 1 + kBorderMargin;
            cameras_.push_back(terms);
        }
        if (grid.separable()) {
            for (int u = 0; u < grid.width(); ++u) {
                const double phi = grid.longitudeAt(u + 0.5);
                columnCos_.push_back(std::cos(phi));
                columnSin_.push_back(std::sin(phi));
            }
            for (int v = 0; v < grid.height(); ++v) {
                const double theta = grid.latitudeAt(v + 0.5);
                rowCos_.push_back(std::cos(theta));
                rowSin_.push_back(std::sin(theta));
            }
        }
        rows_.resize(std::size_t(grid.height()));
        perThreadCounts_.clear();
        interpolate_ = !options.exactProjection;
        segments_ = (grid.width() + kInterpolationStep - 1) / kInterpolationStep;
        nodes_ = segments_ + 3; // segment s uses nodes s .. s + 3 (columns (s - 1) * step .. (s + 2) * step)
    }

    void run(int threads)
    {
        // The sensor planes take a few thousand unprojections per camera: share them out.
        std::atomic<std::size_t> nextCamera{0};
        auto planeWorker = [&] {
            for (std::size_t i = nextCamera++; i < cameras_.size(); i = nextCamera++)
                cameras_[i].planes = sensorPlanes(*cameras_[i].camera, cameras_[i].halfFov);
        };
        {
            std::vector<std::thread> pool;
            for (int i = 1; i < std::min<int>(threads, int(cameras_.size())); ++i)
                pool.emplace_back(planeWorker);
            planeWorker();
            for (auto& thread : pool)
                thread.join();
        }
        std::atomic<int> nextRow{0};
        perThreadCounts_.assign(std::size_t(threads), std::vector<std::uint32_t>(cameras_.size(), 0));
        auto worker = [&](int index) {
            auto& counts = perThreadCounts_[std::size_t(index)];
            RowScratch scratch;
            if (interpolate_) {
                const std::size_t nodes = cameras_.size() * std::size_t(nodes_);
                const std::size_t segments = cameras_.size() * std::size_t(segments_);
                scratch.nodeX.resize(nodes);
                scratch.nodeY.resize(nodes);
                scratch.nodeGain.resize(nodes);
                scratch.nodeState.resize(nodes);
                scratch.fits.resize(segments);
                scratch.segmentState.resize(segments);
            }
            for (;;) {
                const int first = nextRow.fetch_add(kRowsPerTask);
                if (first >= grid_.height())
                    break;
                const int last = std::min(first + kRowsPerTask, grid_.height());
                for (int v = first; v < last; ++v)
                    buildRow(v, counts, scratch);
            }
        };
        std::vector<std::thread> pool;
        for (int i = 1; i < threads; ++i)
            pool.emplace_back(worker, i);
        worker(0);
        for (auto& thread : pool)
            thread.join();
        merge();
    }

private:
    static constexpr int kRowsPerTask = 4;

    Eigen::Vector3d directionOf(int u, int v) const
    {
        if (!grid_.separable())
            return grid_.direction(u, v);
        return Eigen::Vector3d(rowCos_[std::size_t(v)] * columnCos_[std::size_t(u)],
                               rowCos_[std::size_t(v)] * columnSin_[std::size_t(u)],
                               rowSin_[std::size_t(v)]);
    }

    // The direction of column u (any integer, also off the grid) of row v.
    Eigen::Vector3d nodeDirection(int u, int v) const
    {
        if (u >= 0 && u < grid_.width())
            return directionOf(u, v);
        return grid_.directionAt(u + 0.5, v + 0.5);
    }

    // Whether segment `segment` of row v interpolates camera `camera`: its four
    // nodes project and the cubic through them is within the tolerance of the
    // exact projection at the segment's midpoint.
    std::uint8_t decideSegment(int camera, int segment, int v, RowScratch& s) const
    {
        const auto& cam = *cameras_[std::size_t(camera)].camera;
        const std::size_t base = std::size_t(camera) * std::size_t(nodes_) + std::size_t(segment);
        for (std::size_t i = base; i < base + 4; ++i) {
            if (s.nodeState[i] == RowScratch::unknown) {
                const int column = (segment - 1 + int(i - base)) * kInterpolationStep;
                const auto p = cam.project(nodeDirection(column, v));
                s.nodeState[i] = p ? RowScratch::valid : RowScratch::invalid;
                if (p) {
                    s.nodeX[i] = p->x();
                    s.nodeY[i] = p->y();
                    s.nodeGain[i] = cam.correctionGain(*p);
                }
            }
            if (s.nodeState[i] != RowScratch::valid)
                return RowScratch::exact;
        }
        const auto mid = cam.project(nodeDirection(segment * kInterpolationStep + kInterpolationStep / 2, v));
        if (!mid)
            return RowScratch::exact;
        const auto& w = kCubic.at[kInterpolationStep / 2];
        const double dx = w[0] * s.nodeX[base] + w[1] * s.nodeX[base + 1] + w[2] * s.nodeX[base + 2] +
                          w[3] * s.nodeX[base + 3] - mid->x();
        const double dy = w[0] * s.nodeY[base] + w[1] * s.nodeY[base + 1] + w[2] * s.nodeY[base + 2] +
                          w[3] * s.nodeY[base + 3] - mid->y();
        const double error = std::sqrt(dx * dx + dy * dy);
        if (!(error <= kInterpolationTolerance))
            return RowScratch::exact;
        const double gainError = w[0] * s.nodeGain[base] + w[1] * s.nodeGain[base + 1] +
                                 w[2] * s.nodeGain[base + 2] + w[3] * s.nodeGain[base + 3] -
                                 cam.correctionGain(*mid);
        if (!(std::abs(gainError) <= kGainTolerance))
            return RowScratch::exact;
        auto& fit = s.fits[std::size_t(camera) * std::size_t(segments_) + std::size_t(segment)];
        for (std::size_t j = 0; j < 4; ++j) {
            fit.x[j] = s.nodeX[base + j];
            fit.y[j] = s.nodeY[base + j];
            fit.gain[j] = s.nodeGain[base + j];
        }
        fit.bound = 2 * error;
        return RowScratch::interpolated;
    }

    // Whether omega (column u of row v) lands on the sensor of camera
    // c.camera; if so, sets c's position, interpolated flag and error bound.
    [[gnu::always_inline]] bool locate(Candidate& c, int u, int v, const Eigen::Vector3d& omega,
                                       RowScratch& s) const
    {
        const int camera = c.camera;
        const auto& terms = cameras_[std::size_t(camera)];
        const auto& cam = *terms.camera;
        c.bound = 0;
        c.interpolated = false;
        if (interpolate_) {
            const int segment = u / kInterpolationStep;
            const std::size_t si = std::size_t(camera) * std::size_t(segments_) + std::size_t(segment);
            if (s.segmentState[si] == RowScratch::undecided)
                s.segmentState[si] = decideSegment(camera, segment, v, s);
            if (s.segmentState[si] == RowScratch::interpolated) {
                const auto& w = kCubic.at[std::size_t(u - segment * kInterpolationStep)];
                const auto& fit = s.fits[si];
                const double x = w[0] * fit.x[0] + w[1] * fit.x[1] + w[2] * fit.x[2] + w[3] * fit.x[3];
                const double y = w[0] * fit.y[0] + w[1] * fit.y[1] + w[2] * fit.y[2] + w[3] * fit.y[3];
                constexpr double m = kBorderMargin;
                if (x >= m && y >= m && x <= terms.innerRight && y <= terms.innerBottom) {
                    c.position = Eigen::Vector2d(x, y);
                    c.gain = w[0] * fit.gain[0] + w[1] * fit.gain[1] + w[2] * fit.gain[2] + w[3] * fit.gain[3];
                    c.bound = fit.bound;
                    c.interpolated = true;
                    return true;
                }
                if (x < -m || y < -m || x > terms.outerRight || y > terms.outerBottom)
                    return false; // clearly off the sensor
                // Near the border: decided exactly below.
            }
        }
        const auto position = cam.project(omega);
        if (!position || !cam.inSensor(*position))
            return false;
        c.position = *position;
        return true;
    }

    [[gnu::always_inline]] double rawWeight(const CameraTerms& terms, const Candidate& c) const
    {
        switch (options_.blend) {
        case BlendMode::nearest: return c.confidence;
        case BlendMode::feather: {
            const auto& cam = *terms.camera;
            const double border = std::min({c.position.x(), c.position.y(),
                                            cam.width - 1 - c.position.x(),
                                            cam.height - 1 - c.position.y()});
            const double cone =
                terms.focal * (terms.halfFov - std::acos(std::clamp(c.confidence, -1.0, 1.0)));
            return std::max(0.0, std::min(border, cone));
        }
        case BlendMode::gaussian: { // log weight -r^2 / 2 sigma_d^2; exponentiated after ranking
            const double sine2 = std::max(0.0, 1 - c.confidence * c.confidence);
            if (c.confidence >= 0) // r^2 = f^2 sin^2: no square root
                return -sine2 * terms.gaussianScale;
            const double r = terms.focal * (2 - std::sqrt(sine2));
            return -r * r / (2 * sigmaD_ * sigmaD_);
        }
        }
        return 0;
    }

    // The cameras worth testing on row v, in camera order: those whose cone
    // reaches the row, each marked when its sensor planes rule the whole row out
    // (it still counts towards kMaxCandidates where its cone holds omega, as
    // the unfiltered loop counted it). Non-separable grids keep every camera.
    struct RowCamera {
        int index = 0;
        bool offSensor = false;
        int planeCount = 0;                  // sensor planes that can cut on this row
        std::array<SensorPlane, 4> planes{};
    };

    static bool insidePlanes(const RowCamera& entry, const Eigen::Vector3d& omega)
    {
        for (int j = 0; j < entry.planeCount; ++j) {
            const auto& p = entry.planes[std::size_t(j)];
            if (omega.x() * p.nx + omega.y() * p.ny + omega.z() * p.nz > p.limit)
                return false;
        }
        return true;
    }

    int rowCameras(int v, std::array<RowCamera, 64>& out) const
    {
        int n = 0;
        for (std::size_t i = 0; i < cameras_.size(); ++i) {
            const auto& terms = cameras_[i];
            RowCamera entry;
            entry.index = int(i);
            if (grid_.separable()) {
                // omega = (c cos phi, c sin phi, s): over any longitude,
                // omega . a lies within s a_z +- c |a_xy|.
                const double c = rowCos_[std::size_t(v)], s = rowSin_[std::size_t(v)];
                constexpr double kSlack = 1e-9; // far above the rounding of one dot product
                const Eigen::Vector3d& a = terms.axis;
                if (c * std::hypot(a.x(), a.y()) + s * a.z() + kSlack <= terms.cosHalfFov)
                    continue; // the cone misses the row
                for (const auto& p : terms.planes) {
                    const double spread = c * std::hypot(p.nx, p.ny);
                    if (s * p.nz - spread - kSlack > p.limit)
                        entry.offSensor = true;
                    else if (s * p.nz + spread + kSlack > p.limit) // can cut somewhere on the row
                        entry.planes[std::size_t(entry.planeCount++)] = p;
                }
            } else {
                for (const auto& p : terms.planes)
                    if (p.limit < kInfinity)
                        entry.planes[std::size_t(entry.planeCount++)] = p;
            }
            out[std::size_t(n++)] = entry;
        }
        return n;
    }

    // Of the row's cameras, in their order, those whose cone can reach a pixel
    // of columns [first, last] of row v, with their sensor planes narrowed to
    // the segment. The pixels lie within rho of the middle one (a row is an
    // arc of a latitude circle or of a great circle, so the ends are the
    // farthest); over that cap a unit normal at angle beta from the middle
    // takes the values cos(beta +- rho), and a cone of half-angle alpha holds
    // one of them only if it reaches within alpha + rho of the middle. A
    // camera off its sensor over the whole segment is dropped unless it could
    // still count towards kMaxCandidates for the Gaussian and nearest ranking.
    int segmentCameras(int v, int first, int last, const std::array<RowCamera, 64>& active,
                       int activeCount, bool countsOffSensor, std::array<RowCamera, 64>& out) const
    {
        const Eigen::Vector3d middle = directionOf((first + last) / 2, v);
        const double cosRho = std::clamp(std::min(middle.dot(directionOf(first, v)),
                                                  middle.dot(directionOf(last, v))), -1.0, 1.0);
        const double sinRho = std::sqrt(1 - cosRho * cosRho);
        const double rho = std::acos(cosRho);
        constexpr double kSlack = 1e-9; // far above the rounding of these few operations
        int n = 0;
        for (int a = 0; a < activeCount; ++a) {
            const RowCamera& entry = active[std::size_t(a)];
            const auto& terms = cameras_[std::size_t(entry.index)];
            const bool reaches =
                terms.halfFov + rho >= std::numbers::pi ||
                middle.dot(terms.axis) + kSlack > terms.cosHalfFov * cosRho - terms.sinHalfFov * sinRho;
            if (!reaches)
                continue;
            RowCamera narrowed;
            narrowed.index = entry.index;
            narrowed.offSensor = entry.offSensor;
            for (int j = 0; j < entry.planeCount && !narrowed.offSensor; ++j) {
                const auto& p = entry.planes[std::size_t(j)];
                const double d = std::clamp(middle.x() * p.nx + middle.y() * p.ny + middle.z() * p.nz, -1.0, 1.0);
                const double side = std::sqrt(1 - d * d) * sinRho;
                const double highest = d >= cosRho ? 1.0 : d * cosRho + side;
                const double lowest = -d >= cosRho ? -1.0 : d * cosRho - side;
                if (lowest - kSlack > p.limit)
                    narrowed.offSensor = true; // the plane rules out the whole segment
                else if (highest + kSlack > p.limit)
                    narrowed.planes[std::size_t(narrowed.planeCount++)] = p;
            }
            if (narrowed.offSensor && !countsOffSensor)
                continue;
            out[std::size_t(n++)] = narrowed;
        }
        return n;
    }

    void buildRow(int v, std::vector<std::uint32_t>& counts, RowScratch& scratch)
    {
        RowStats& row = rows_[std::size_t(v)];
        std::array<Candidate, kMaxCandidates> candidates;
        const int k = options_.k;
        const int width = grid_.width();
        const std::uint64_t empty = Contribution().pack();
        std::uint64_t* rowSlots = result_.lut.entries.data() + std::size_t(v) * std::size_t(width) * std::size_t(k);
        std::uint8_t* rowOverlap =
            options_.recordOverlap ? result_.stats.overlap.data() + std::size_t(v) * std::size_t(width) : nullptr;

        std::array<RowCamera, 64> active;
        const int activeCount = rowCameras(v, active);
        bool anyOnSensor = false;
        for (int i = 0; i < activeCount; ++i)
            anyOnSensor = anyOnSensor || !active[std::size_t(i)].offSensor;
        if (interpolate_) // forget the previous row's nodes and verdicts
            for (int i = 0; i < activeCount; ++i) {
                const std::size_t camera = std::size_t(active[std::size_t(i)].index);
                std::fill_n(scratch.nodeState.begin() + std::ptrdiff_t(camera * std::size_t(nodes_)), nodes_,
                            RowScratch::unknown);
                std::fill_n(scratch.segmentState.begin() + std::ptrdiff_t(camera * std::size_t(segments_)),
                            segments_, RowScratch::undecided);
            }
        if (!anyOnSensor) { // no camera can image this row: all of it uncovered
            std::fill(rowSlots, rowSlots + std::size_t(width) * std::size_t(k), empty);
            if (rowOverlap)
                std::fill(rowOverlap, rowOverlap + width, std::uint8_t(0));
            row.uncovered += std::uint32_t(width);
            return;
        }

        // Gaussian and nearest weights depend on omega . t alone: rank the
        // cameras whose cone holds omega first, then project only until K
        // of them land on their sensors. Feather needs every position.
        const bool weightBeforeProjection = options_.blend != BlendMode::feather;
        const int wanted = options_.recordOverlap ? kMaxCandidates
                           : options_.blend == BlendMode::nearest ? 1 : k;
        // The ranking stops at kMaxCandidates cameras in their cones: where
        // fewer reach the row, cameras off their sensors cannot matter.
        const bool countsOffSensor = weightBeforeProjection && activeCount > kMaxCandidates;
        std::array<RowCamera, 64> near; // the active cameras that can reach this segment
        int nearCount = 0;
        for (int u = 0; u < width; ++u) {
            if (u % kInterpolationStep == 0)
                nearCount = segmentCameras(v, u, std::min(u + kInterpolationStep, width) - 1, active,
                                           activeCount, countsOffSensor, near);
            const Eigen::Vector3d omega = directionOf(u, v);
            int found = 0;
            int inCone = 0; // cameras whose cone holds omega, on or off their sensor
            for (int n = 0; n < nearCount; ++n) {
                if ((weightBeforeProjection ? inCone : found) >= kMaxCandidates)
                    break;
                const RowCamera& entry = near[std::size_t(n)];
                const auto& terms = cameras_[std::size_t(entry.index)];
                const double confidence = omega.dot(terms.axis);
                if (confidence <= terms.cosHalfFov)
                    continue;
                ++inCone;
                // Off the sensor for certain: its projection would fail.
                if (entry.offSensor || !insidePlanes(entry, omega))
                    continue;
                Candidate& c = candidates[std::size_t(found)];
                c.camera = entry.index;
                c.confidence = confidence;
                if (weightBeforeProjection) {
                    c.weight = rawWeight(terms, c);
                    ++found;
                    continue;
                }
                if (!locate(c, u, v, omega, scratch))
                    continue;
                c.weight = rawWeight(terms, c);
                ++found;
            }
            // Strongest first; the camera index breaks ties, a strict total
            // order, so taking the strongest remaining one at a time gives
            // the sorted order (and stops as soon as enough are taken).
            auto stronger = [&](std::uint8_t a, std::uint8_t b) {
                const Candidate& x = candidates[a];
                const Candidate& y = candidates[b];
                return x.weight != y.weight ? x.weight > y.weight : x.camera < y.camera;
            };
            std::array<Candidate*, kMaxCandidates> ranked;
            const int picks = weightBeforeProjection ? wanted : std::min(found, k);
            int seen = 0;
            // The usual case first: one or two wanted, and the strongest land
            // on their sensors. One pass finds both; any miss redoes it in full.
            if (weightBeforeProjection && picks <= 2 && found > 0) {
                std::uint8_t first = 0, second = 0;
                for (int i = 1; i < found; ++i) {
                    const auto index = static_cast<std::uint8_t>(i);
                    if (stronger(index, first)) {
                        second = first;
                        first = index;
                    } else if (second == first || stronger(index, second)) {
                        second = index;
                    }
                }
                const int needed = std::min(picks, found);
                if (locate(candidates[first], u, v, omega, scratch) &&
                    (needed == 1 || locate(candidates[second], u, v, omega, scratch))) {
                    ranked[0] = &candidates[first];
                    ranked[1] = &candidates[second];
                    seen = needed;
                }
            }
            std::array<std::uint8_t, kMaxCandidates> order;
            if (seen == 0)
                for (int i = 0; i < found; ++i)
                    order[std::size_t(i)] = static_cast<std::uint8_t>(i);
            for (int remaining = seen == 0 ? found : 0; seen < picks && remaining > 0;) {
                int best = 0;
                for (int i = 1; i < remaining; ++i)
                    if (stronger(order[std::size_t(i)], order[std::size_t(best)]))
                        best = i;
                Candidate& c = candidates[order[std::size_t(best)]];
                order[std::size_t(best)] = order[std::size_t(--remaining)];
                if (weightBeforeProjection && !locate(c, u, v, omega, scratch))
                    continue;
                ranked[std::size_t(seen++)] = &c;
            }
            if (weightBeforeProjection)
                found = seen;
            if (rowOverlap)
                rowOverlap[u] = static_cast<std::uint8_t>(std::min(found, 255));
            std::uint64_t* slots = rowSlots + std::size_t(u) * std::size_t(k);
            std::fill(slots, slots + k, empty);
            if (found == 0) {
                ++row.uncovered;
                continue;
            }
            int kept = options_.blend == BlendMode::nearest ? 1 : std::min(k, found);
            std::array<double, kMaxK> weights{};
            double bestConfidence = ranked[0]->confidence;
            for (int j = 0; j < kept; ++j) // the kept ones only: independent of recordOverlap
                bestConfidence = std::max(bestConfidence, ranked[std::size_t(j)]->confidence);
            for (int j = 0; j < kept; ++j) {
                const auto& c = *ranked[std::size_t(j)];
                switch (options_.blend) {
                case BlendMode::nearest: weights[std::size_t(j)] = 1; break;
                case BlendMode::feather: weights[std::size_t(j)] = c.weight; break;
                case BlendMode::gaussian: // exp(0) is exactly 1: no call for the strongest
                    weights[std::size_t(j)] = j == 0 ? 1.0 : std::exp(c.weight - ranked[0]->weight);
                    break;
                }
            }
            if (!(weights[0] > 0)) { // all on a border: fall back to the strongest alone
                kept = 1;
                weights[0] = 1;
            }
            std::array<std::uint32_t, kMaxK> quantized{};
            if (kept == 1) // what quantizeUnitySum gives one positive weight
                quantized[0] = Contribution::kWeightOne;
            else if (kept == 2)
                quantizePair(weights[0], weights[1], quantized);
            else
                quantizeUnitySum(std::span<const double>(weights.data(), std::size_t(kept)),
                                 Contribution::kWeightOne,
                                 std::span<std::uint32_t>(quantized.data(), std::size_t(kept)));
            const bool rangeTerm =
                options_.blend == BlendMode::gaussian && bestConfidence < confidenceThreshold_;
            int slot = 0;
            for (int j = 0; j < kept; ++j) {
                if (quantized[std::size_t(j)] == 0)
                    continue; // a weight that rounds to nothing is not fetched
                const auto& c = *ranked[std::size_t(j)];
                const auto& cam = *cameras_[std::size_t(c.camera)].camera;
                Contribution out;
                out.camera = static_cast<std::uint8_t>(c.camera);
                out.x = static_cast<std::uint16_t>(roundHalfAway(c.position.x() * 16));
                out.y = static_cast<std::uint16_t>(roundHalfAway(c.position.y() * 16));
                out.weight = static_cast<std::uint16_t>(quantized[std::size_t(j)]);
                out.rangeTerm = rangeTerm;
                const double gain = c.interpolated ? c.gain : cam.correctionGain(c.position);
                const long fixedGain = roundHalfAway(gain * (1 << Contribution::kGainFracBits));
                row.clampedGains += fixedGain > long(Contribution::kMaxGain);
                out.gain = static_cast<std::uint16_t>(std::min<long>(fixedGain, long(Contribution::kMaxGain)));
                slots[slot++] = out.pack();
                const double dx = out.sourceX() - c.position.x();
                const double dy = out.sourceY() - c.position.y();
                // Single precision is plenty for a statistic (and faster); the
                // factor covers its rounding, so the estimate stays an upper bound.
                constexpr double kRoundingUp = 1 + 1.0 / (1 << 20);
                const double error = double(std::sqrt(float(dx * dx + dy * dy))) * kRoundingUp + c.bound;
                row.errorMax = std::max(row.errorMax, error);
                row.errorSum += error;
                ++row.contributions;
                if (c.interpolated)
                    ++row.interpolated;
                ++counts[std::size_t(c.camera)];
            }
        }
    }

    void merge()
    {
        auto& stats = result_.stats;
        double errorSum = 0;
        for (const auto& row : rows_) {
            stats.uncoveredPixels += row.uncovered;
            stats.contributions += row.contributions;
            stats.interpolatedContributions += row.interpolated;
            stats.clampedGains += row.clampedGains;
            stats.positionErrorMax = std::max(stats.positionErrorMax, row.errorMax);
            errorSum += row.errorSum;
        }
        stats.positionErrorMean = stats.contributions ? errorSum / double(stats.contributions) : 0;
        for (std::size_t i = 0; i < cameras_.size(); ++i)
            for (const auto& counts : perThreadCounts_)
                result_.lut.cameras[i].pixels += counts[i];
    }

    double sigmaD_ = 0;
    double confidenceThreshold_ = 0;
    const PanoramaGrid& grid_;
    const BuildOptions& options_;
    BuildResult& result_;
    std::vector<CameraTerms> cameras_;
    std::vector<double> columnCos_, columnSin_, rowCos_, rowSin_;
    std::vector<RowStats> rows_;
    std::vector<std::vector<std::uint32_t>> perThreadCounts_;
    bool interpolate_ = true;
    int segments_ = 0; // interpolation segments per row
    int nodes_ = 0;    // their nodes per row and camera
};

Status checkInputs(const calib::Rig& rig, const BuildOptions& options)
{
    if (options.maxK < 1 || options.maxK > kMaxK)
        return fail(Errc::invalid_argument, "max contributions " + std::to_string(options.maxK) + " is not 1..4");
    if (options.k < 1 || options.k > options.maxK)
        return fail(Errc::invalid_argument, "K = " + std::to_string(options.k) + " is not 1.." +
                                                std::to_string(options.maxK) +
                                                " (the stitcher's max_contributions)");
    if (options.blend == BlendMode::gaussian && !(options.sigmaD >= 1 && options.sigmaD < 65536))
        return fail(Errc::invalid_argument, "sigma_d " + std::to_string(options.sigmaD) +
                                                " is not between 1 and 65535 source pixels");
    if (!(options.sigmaR >= 0 && options.sigmaR < 1))
        return fail(Errc::invalid_argument, "sigma_r must be in [0, 1)");
    if (!(options.confidenceThreshold >= 0 && options.confidenceThreshold < 1))
        return fail(Errc::invalid_argument, "confidence threshold must be in [0, 1)");
    if (rig.cameras.size() > 63)
        return fail(Errc::invalid_argument, "the LUT format indexes at most 63 cameras, the rig has " +
                                                std::to_string(rig.cameras.size()));
    if (auto status = rig.validate(); !status)
        return status;
    for (const auto& camera : rig.cameras) {
        if (camera.width - 1 > kSourceLimit || camera.height - 1 > kSourceLimit)
            return fail(Errc::invalid_argument, "camera \"" + camera.id + "\": resolution " +
                                                    std::to_string(camera.width) + "x" +
                                                    std::to_string(camera.height) +
                                                    " exceeds the LUT's u12.4 source positions (4096)");
        if (camera.id.size() > LutCamera::kMaxIdBytes)
            return fail(Errc::invalid_argument, "camera \"" + camera.id + "\": id longer than 19 bytes");
    }
    return ok();
}

} // namespace

Result<BuildResult> buildLut(const calib::Rig& rig, const PanoramaGrid& grid,
                             const BuildOptions& options)
{
    if (auto status = checkInputs(rig, options); !status)
        return fail(status.error());
    if (const auto bytes = lutEntryBytes(grid.width(), grid.height(), options.k);
        bytes > kMaxLutEntryBytes)
        return fail(Errc::invalid_argument,
                    "LUT: " + std::to_string(grid.width()) + "x" + std::to_string(grid.height()) +
                        " with K=" + std::to_string(options.k) + " needs " +
                        std::to_string(bytes >> 20) + " MiB of entries, more than the " +
                        std::to_string(kMaxLutEntryBytes >> 20) + " MiB maximum");
    BuildResult result;
    Lut& lut = result.lut;
    lut.grid = grid.params();
    lut.k = options.k;
    lut.blend = options.blend;
    // What the header can hold is what the build uses.
    lut.sigmaD = options.blend == BlendMode::gaussian ? quantizeTo(options.sigmaD, 16) : 0;
    lut.sigmaR = options.blend == BlendMode::gaussian ? quantizeTo(options.sigmaR, 16) : 0;
    lut.confidenceThreshold =
        options.blend == BlendMode::gaussian ? quantizeTo(options.confidenceThreshold, 16) : 0;
    lut.calibrationHash = rig.calibrationHash();
    for (const auto& camera : rig.cameras)
        lut.cameras.push_back({camera.id, static_cast<std::uint16_t>(camera.width),
                               static_cast<std::uint16_t>(camera.height), 0});
    // Not zero-filled (EntryVector): buildRow writes every word, in parallel.
    lut.entries.resize(lut.pixelCount() * std::size_t(options.k));
    if (options.recordOverlap)
        result.stats.overlap.assign(lut.pixelCount(), 0);
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = std::clamp(options.threads > 0 ? options.threads : cores, 1, std::max(1, grid.height()));
    Builder(rig, grid, options, lut.sigmaD, lut.confidenceThreshold, result).run(threads);
    return result;
}


Result<LatitudeBand> coveredLatitudes(const calib::Rig& rig)
{
    if (auto status = rig.validate(); !status)
        return fail(status.error());
    double lowest = kInfinity, highest = -kInfinity;
    for (const auto& camera : rig.cameras) {
        const double halfFov = camera.fovRadians / 2;
        const double cosHalfFov = std::cos(halfFov);
        if (!monotonicOverCone(camera, halfFov))
            return fail(Errc::unsupported, "camera \"" + camera.id +
                                               "\": its lens folds back inside the field of view, "
                                               "the covered latitudes cannot be bounded from its sensor border");
        double low = kInfinity, high = -kInfinity, step = 0;
        auto take = [&](const Eigen::Vector3d& ray) { // camera frame, imaged
            const double z = std::clamp((camera.rotation * ray).z(), -1.0, 1.0);
            low = std::min(low, std::asin(z));
            high = std::max(high, std::asin(z));
        };
        const double w = camera.width - 1, h = camera.height - 1;
        const std::array<std::array<double, 4>, 4> edges{{{0, 0, w, 0}, {w, 0, w, h}, {w, h, 0, h}, {0, h, 0, 0}}};
        for (const auto& e : edges) {
            const int n = std::max(1, int(std::ceil(std::max(std::abs(e[2] - e[0]), std::abs(e[3] - e[1])) /
                                                    kBandBorderStep)));
            Eigen::Vector3d previous = Eigen::Vector3d::Zero();
            bool havePrevious = false;
            for (int i = 0; i <= n; ++i) {
                const double f = double(i) / n;
                const Eigen::Vector3d ray =
                    camera.unprojectCameraFrame(Eigen::Vector2d(e[0] + (e[2] - e[0]) * f, e[1] + (e[3] - e[1]) * f));
                if (!ray.allFinite() || !(ray.z() > cosHalfFov) || !camera.projectCameraFrame(ray)) {
                    havePrevious = false;
                    continue;
                }
                if (havePrevious)
                    step = std::max(step, (ray - previous).norm());
                previous = ray;
                havePrevious = true;
                take(ray);
            }
        }
        for (int i = 0; i < kBandRimSamples; ++i) {
            const double psi = 2 * std::numbers::pi * i / kBandRimSamples;
            const Eigen::Vector3d ray(std::sin(halfFov) * std::cos(psi), std::sin(halfFov) * std::sin(psi),
                                      std::cos(halfFov));
            if (const auto pixel = camera.projectCameraFrame(ray); pixel && camera.inSensor(*pixel)) {
                step = std::max(step, 2 * std::numbers::pi * std::sin(halfFov) / kBandRimSamples);
                take(ray);
            }
        }
        for (const double pole : {1.0, -1.0}) {
            const Eigen::Vector3d ray = camera.rotation.transpose() * Eigen::Vector3d(0, 0, pole);
            if (const auto pixel = camera.projectCameraFrame(ray);
                ray.z() > cosHalfFov && pixel && camera.inSensor(*pixel))
                take(ray);
        }
        if (low > high)
            continue; // images nothing
        // An angle of `step` on the sphere moves the latitude by at most as much.
        lowest = std::min(lowest, low - step);
        highest = std::max(highest, high + step);
    }
    if (lowest > highest)
        return fail(Errc::invalid_argument, "rig \"" + rig.name + "\": no camera images any direction");
    return LatitudeBand{std::max(lowest, -std::numbers::pi / 2), std::min(highest, std::numbers::pi / 2)};
}


Result<LatitudeBand> autoLatitudes(const calib::Rig& rig, const GridParams& grid)
{
    auto band = coveredLatitudes(rig);
    if (!band)
        return band;
    if (grid.type == GridType::rectilinear)
        return fail(Errc::invalid_argument, "a rectilinear view has no latitude range");
    constexpr double kPoleLimit = std::numbers::pi / 2 - 1e-6; // PanoramaGrid's cylinder bound
    if (grid.type == GridType::cylinder && (band->min <= -kPoleLimit || band->max >= kPoleLimit))
        return fail(Errc::invalid_argument, "rig \"" + rig.name + "\" sees a pole, which a cylinder cannot reach");
    auto imaged = [&](const Eigen::Vector3d& direction) {
        for (const auto& camera : rig.cameras)
            if (direction.dot(camera.opticalAxis()) > std::cos(camera.fovRadians / 2))
                if (const auto pixel = camera.project(direction); pixel && camera.inSensor(*pixel))
                    return true;
        return false;
    };
    GridParams params = grid;
    // The band's edges in rows of at most 4 x height quarter-row steps each.
    for (int step = 0; step < 4 * grid.height; ++step) {
        params.latMin = band->min;
        params.latMax = band->max;
        auto g = PanoramaGrid::create(params);
        if (!g)
            return fail(g.error());
        auto rowSeen = [&](int v) {
            for (int u = 0; u < g->width(); ++u)
                if (imaged(g->direction(u, v)))
                    return true;
            return false;
        };
        const bool top = rowSeen(0), bottom = rowSeen(g->height() - 1);
        if (top && bottom)
            return *band;
        // A quarter of a row, in latitude at that edge.
        if (!top)
            band->max = g->latitudeAt(0.25);
        if (!bottom)
            band->min = g->latitudeAt(g->height() - 0.25);
        if (!(band->min < band->max))
            break;
    }
    return fail(Errc::invalid_argument, "rig \"" + rig.name + "\": no latitude band of " +
                                            std::to_string(grid.height) + " rows has a covered pixel in each row");
}

} // namespace camhead::lut
