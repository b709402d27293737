// Per-camera gain and colour from the overlaps of one capture: log-domain least squares.
#include "camhead/calib/photometric_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>

namespace camhead::calib {

namespace {

// The overlap statistics are per pair (cameras^2 counters): far more than any LUT's 63.
constexpr std::size_t kMaxCameras = 1024;

// One direction seen by two cameras: the log ratio of what they recorded, per channel.
struct Sample {
    std::uint16_t a = 0, b = 0;
    std::array<double, 3> logRatio{};
};

// What camera `camera` recorded of a direction: linear signal per channel, vignetting undone.
std::optional<std::array<double, 3>> look(const Camera& camera, const PhotometricFrame& frame,
                                          const Eigen::Vector3d& direction, const PhotometricOptions& o)
{
    if (!camera.inFieldOfView(direction))
        return std::nullopt;
    const auto p = camera.project(direction);
    const double m = o.edgeMargin;
    if (!p || !(p->x() >= m && p->y() >= m && p->x() <= frame.width - 1 - m && p->y() <= frame.height - 1 - m))
        return std::nullopt;
    const int x0 = int(std::floor(p->x())), y0 = int(std::floor(p->y()));
    const double fx = p->x() - x0, fy = p->y() - y0;
    const auto code = [&](int x, int y, int c) {
        return double(frame.rgb[(std::size_t(y) * std::size_t(frame.width) + std::size_t(x)) * 3 + std::size_t(c)]);
    };
    const double dark = double(frame.black) + o.darkCodes;
    const double clipped = o.clippedFraction * frame.white;
    std::array<double, 3> out{};
    for (int c = 0; c < 3; ++c) {
        double v = 0;
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                const double q = code(x0 + i, y0 + j, c);
                if (q <= dark || q >= clipped)
                    return std::nullopt;
                v += (i ? fx : 1 - fx) * (j ? fy : 1 - fy) * q;
            }
        out[std::size_t(c)] = (v - frame.black) / frame.exposure * camera.vignettingGain(*p);
    }
    // Texture: the green of the 5 x 5 neighbourhood (the margin keeps it on the sensor).
    const int cx = int(std::lround(p->x())), cy = int(std::lround(p->y()));
    const int r = std::min(2, o.edgeMargin);
    double lo = 1e300, hi = 0;
    for (int y = cy - r; y <= cy + r; ++y)
        for (int x = cx - r; x <= cx + r; ++x) {
            const double g = code(x, y, 1) - frame.black;
            lo = std::min(lo, g);
            hi = std::max(hi, g);
        }
    if (!(lo > 0) || hi / lo - 1 > o.maxLocalContrast)
        return std::nullopt;
    return out;
}

// Directions spread evenly over the sphere (a Fibonacci lattice).
Eigen::Vector3d fibonacciDirection(std::size_t k, std::size_t n)
{
    const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
    const double z = 1 - (2 * double(k) + 1) / double(n);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = golden * double(k);
    return {r * std::cos(phi), r * std::sin(phi), z};
}

std::size_t findRoot(std::vector<std::size_t>& parent, std::size_t i)
{
    while (parent[i] != i)
        i = parent[i] = parent[parent[i]];
    return i;
}

// Per channel, the log sensitivities of the cameras in `index` (rig camera -> unknown, or -1)
// from the kept samples, with their sum 0: (L + 1 1^T) s = b, L the overlap graph's Laplacian
// (connected, so 1 spans its null space and b, summing to 0, is orthogonal to it).
std::array<Eigen::VectorXd, 3> solve(const std::vector<Sample>& samples, const std::vector<char>& keep,
                                     const std::vector<int>& index, int unknowns)
{
    Eigen::MatrixXd L = Eigen::MatrixXd::Ones(unknowns, unknowns);
    std::array<Eigen::VectorXd, 3> b;
    for (auto& v : b)
        v = Eigen::VectorXd::Zero(unknowns);
    for (std::size_t k = 0; k < samples.size(); ++k) {
        if (!keep[k])
            continue;
        const int i = index[samples[k].a], j = index[samples[k].b];
        L(i, i) += 1;
        L(j, j) += 1;
        L(i, j) -= 1;
        L(j, i) -= 1;
        for (std::size_t c = 0; c < 3; ++c) {
            b[c](i) += samples[k].logRatio[c];
            b[c](j) -= samples[k].logRatio[c];
        }
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(L);
    std::array<Eigen::VectorXd, 3> s;
    for (std::size_t c = 0; c < 3; ++c)
        s[c] = ldlt.solve(b[c]);
    return s;
}

double rmsPercent(double sumSquares, std::size_t count)
{
    return count ? 100 * std::sqrt(sumSquares / double(count)) : 0;
}

} // namespace

Result<PhotometricFit> fitPhotometry(const Rig& rig, std::span<const PhotometricFrame> frames,
                                     const PhotometricOptions& o)
{
    const std::size_t n = rig.cameras.size();
    if (frames.size() != n)
        return fail(Errc::invalid_argument, "photometric fit: " + std::to_string(frames.size()) +
                                                " frames for a rig of " + std::to_string(n) + " cameras");
    if (n > kMaxCameras)
        return fail(Errc::invalid_argument, "photometric fit: more than " + std::to_string(kMaxCameras) + " cameras");
    for (std::size_t i = 0; i < n; ++i) {
        const auto& f = frames[i];
        const auto& c = rig.cameras[i];
        if (f.width == 0)
            continue;
        if (f.width != c.width || f.height != c.height ||
            f.rgb.size() != std::size_t(f.width) * std::size_t(f.height) * 3)
            return fail(Errc::invalid_argument, "photometric fit: the frame of camera " + c.id + " is " +
                                                    std::to_string(f.width) + "x" + std::to_string(f.height) +
                                                    ", the camera " + std::to_string(c.width) + "x" +
                                                    std::to_string(c.height));
        if (!(f.exposure > 0) || !std::isfinite(f.exposure) || f.white <= f.black)
            return fail(Errc::invalid_argument, "photometric fit: camera " + c.id +
                                                    ": exposure must be positive and white above black");
    }
    if (o.directions < 2 || !(o.outlierSigmas > 0) || !(o.maxLocalContrast >= 0) || o.edgeMargin < 1 ||
        o.minPairSamples < 1 || !(o.clippedFraction > 0 && o.clippedFraction <= 1))
        return fail(Errc::invalid_argument, "photometric fit: options out of range");

    // Every pair of cameras seeing a direction of the lattice gives a sample.
    std::vector<Sample> samples;
    std::vector<std::optional<std::array<double, 3>>> seen(n);
    for (std::size_t k = 0; k < o.directions; ++k) {
        const Eigen::Vector3d d = fibonacciDirection(k, o.directions);
        for (std::size_t i = 0; i < n; ++i)
            seen[i] = frames[i].width ? look(rig.cameras[i], frames[i], d, o) : std::nullopt;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = i + 1; seen[i] && j < n; ++j)
                if (seen[j]) {
                    Sample s;
                    s.a = std::uint16_t(i);
                    s.b = std::uint16_t(j);
                    for (std::size_t c = 0; c < 3; ++c)
                        s.logRatio[c] = std::log((*seen[i])[c]) - std::log((*seen[j])[c]);
                    samples.push_back(s);
                }
    }

    // Pairs with enough samples; the largest group of cameras they connect is fitted.
    std::vector<std::size_t> pairCount(n * n, 0);
    for (const auto& s : samples)
        ++pairCount[std::size_t(s.a) * n + s.b];
    std::vector<std::size_t> parent(n);
    std::iota(parent.begin(), parent.end(), std::size_t(0));
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
            if (pairCount[i * n + j] >= o.minPairSamples)
                parent[findRoot(parent, i)] = findRoot(parent, j);
    std::vector<std::size_t> groupSize(n, 0);
    for (std::size_t i = 0; i < n; ++i)
        if (frames[i].width)
            ++groupSize[findRoot(parent, i)];
    const std::size_t group = std::size_t(std::max_element(groupSize.begin(), groupSize.end()) - groupSize.begin());
    if (groupSize[group] < 2)
        return fail(Errc::not_found, "photometric fit: no two cameras share " + std::to_string(o.minPairSamples) +
                                         " usable samples in an overlap (dark, clipped or textured scene, or "
                                         "cameras that do not overlap)");
    std::vector<int> index(n, -1);
    int unknowns = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (frames[i].width && findRoot(parent, i) == group)
            index[i] = unknowns++;
    std::vector<char> keep(samples.size(), 0);
    for (std::size_t k = 0; k < samples.size(); ++k) {
        const auto& s = samples[k];
        keep[k] = index[s.a] >= 0 && index[s.b] >= 0 && pairCount[std::size_t(s.a) * n + s.b] >= o.minPairSamples;
    }

    auto residual = [&](const std::array<Eigen::VectorXd, 3>& s, const Sample& x, std::size_t c) {
        return x.logRatio[c] - (s[c](index[x.a]) - s[c](index[x.b]));
    };
    auto solution = solve(samples, keep, index, unknowns);
    // Outliers (parallax, a moving object, a registration error at an edge): dropped once.
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < samples.size(); ++k)
        for (std::size_t c = 0; keep[k] && c < 3; ++c) {
            sum += residual(solution, samples[k], c) * residual(solution, samples[k], c);
            ++count;
        }
    // At least 1e-6 (log units): noise-free synthetic data would otherwise lose every sample.
    const double bound =
        std::max(1e-6, o.outlierSigmas * std::sqrt(sum / double(std::max<std::size_t>(count, 1))));
    PhotometricFit fit;
    std::vector<char> inliers = keep;
    std::size_t outliers = 0;
    for (std::size_t k = 0; k < samples.size(); ++k)
        for (std::size_t c = 0; inliers[k] && c < 3; ++c)
            if (std::abs(residual(solution, samples[k], c)) > bound) {
                inliers[k] = 0;
                ++outliers;
            }
    // Dropping them must leave every fitted camera connected (the system stays regular).
    std::vector<std::size_t> left(n * n, 0);
    for (std::size_t k = 0; k < samples.size(); ++k)
        left[std::size_t(samples[k].a) * n + samples[k].b] += std::size_t(inliers[k]);
    std::iota(parent.begin(), parent.end(), std::size_t(0));
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
            if (left[i * n + j] > 0 && index[i] >= 0 && index[j] >= 0)
                parent[findRoot(parent, i)] = findRoot(parent, j);
    const std::size_t first = std::size_t(std::find_if(index.begin(), index.end(), [](int v) { return v >= 0; }) - index.begin());
    std::size_t connected = 0;
    for (std::size_t i = 0; i < n; ++i)
        connected += index[i] >= 0 && findRoot(parent, i) == findRoot(parent, first);
    if (connected == std::size_t(unknowns)) {
        keep = std::move(inliers);
        fit.outliers = outliers;
        solution = solve(samples, keep, index, unknowns);
    }

    // The overlaps fix only ratios (the gauge: log sensitivities sum to 0 over the fitted
    // cameras). The fitted cameras keep the rig's mean log sensitivity over the same cameras,
    // per channel, so a camera left out (no frame, not connected) stays on their scale.
    std::array<double, 3> offset{};
    for (std::size_t i = 0; i < n; ++i)
        if (index[i] >= 0)
            for (std::size_t c = 0; c < 3; ++c)
                offset[c] += std::log(rig.cameras[i].gain * rig.cameras[i].colour[c]) / unknowns;
    fit.cameras.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        auto& cam = fit.cameras[i];
        cam.id = rig.cameras[i].id;
        cam.gain = rig.cameras[i].gain;
        cam.colour = rig.cameras[i].colour;
        if (index[i] < 0)
            continue;
        cam.fitted = true;
        for (std::size_t c = 0; c < 3; ++c)
            solution[c](index[i]) += offset[c];
        const double mean = (solution[0](index[i]) + solution[1](index[i]) + solution[2](index[i])) / 3;
        cam.gain = std::exp(mean);
        for (std::size_t c = 0; c < 3; ++c)
            cam.colour[c] = std::exp(solution[c](index[i]) - mean);
    }
    // Mismatch across the overlaps, before (the rig's gain and colour) and after (the fit's).
    std::vector<double> before(n, 0), after(n, 0);
    std::vector<std::size_t> per(n, 0);
    std::vector<std::size_t> used(n * n, 0);
    double totalBefore = 0, totalAfter = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
        if (!keep[k])
            continue;
        const auto& x = samples[k];
        const auto& ca = rig.cameras[x.a];
        const auto& cb = rig.cameras[x.b];
        for (std::size_t c = 0; c < 3; ++c) {
            const double rb = std::expm1(x.logRatio[c] - std::log(ca.gain * ca.colour[c] / (cb.gain * cb.colour[c])));
            const double ra = std::expm1(residual(solution, x, c));
            for (std::size_t i : {std::size_t(x.a), std::size_t(x.b)}) {
                before[i] += rb * rb;
                after[i] += ra * ra;
            }
            totalBefore += rb * rb;
            totalAfter += ra * ra;
        }
        ++per[x.a];
        ++per[x.b];
        ++fit.samples;
        ++used[std::size_t(x.a) * n + x.b];
    }
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
            if (used[i * n + j])
                fit.pairs.push_back({i, j, used[i * n + j]});
    for (std::size_t i = 0; i < n; ++i) {
        fit.cameras[i].samples = per[i];
        fit.cameras[i].mismatchBeforePercent = rmsPercent(before[i], 3 * per[i]);
        fit.cameras[i].mismatchAfterPercent = rmsPercent(after[i], 3 * per[i]);
    }
    fit.mismatchBeforePercent = rmsPercent(totalBefore, 3 * fit.samples);
    fit.mismatchAfterPercent = rmsPercent(totalAfter, 3 * fit.samples);
    return fit;
}

Rig applyPhotometry(const Rig& rig, const PhotometricFit& fit)
{
    Rig out = rig;
    for (std::size_t i = 0; i < out.cameras.size() && i < fit.cameras.size(); ++i)
        if (fit.cameras[i].fitted) {
            out.cameras[i].gain = fit.cameras[i].gain;
            out.cameras[i].colour = fit.cameras[i].colour;
        }
    return out;
}

} // namespace camhead::calib
