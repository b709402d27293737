// Rig calibration: overlap pairs, the bundle adjustment and the error figures
// (camhead/calib/rig_calibration.hpp says what is modelled and why).
#include "camhead/calib/rig_calibration.hpp"
#include "camhead/calib/rig_perturb.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

namespace camhead::calib {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
// Per camera: rotation w (3), focal scale s (1), principal point (2), distortion (5).
constexpr int K = 11;
constexpr int kRot = 0, kFocal = 3, kPrincipal = 4, kDistortion = 6;
// The prior's standard deviations: focal scale (2 %) and each distortion coefficient.
constexpr double kFocalPrior = 0.02, kDistortionPrior = 0.01;
// A parameter change below these is no change at all (each moves a pixel by well under
// 1e-3 px): rotation (rad), focal scale, principal point (px), distortion coefficients.
constexpr std::array<double, K> kStepResolution{1e-7, 1e-7, 1e-7, 1e-7, 1e-4, 1e-4, 1e-7, 1e-7, 1e-7, 1e-7, 1e-7};

int distortionCount(LensModel model)
{
    switch (model) {
    case LensModel::pinhole:
        return 5;
    case LensModel::fisheye:
        return 4;
    case LensModel::ftheta:
        return 2;
    }
    return 0;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
    return std::atan2(a.cross(b).norm(), a.dot(b)) * kDeg;
}

std::optional<Eigen::Vector2d> residual(const Camera& camera, const Eigen::Vector3d& direction,
                                        const Eigen::Vector2d& pixel)
{
    auto p = camera.project(direction);
    if (!p)
        return std::nullopt;
    return *p - pixel;
}

// The camera's state: rotation (updated on the world side), focal scale, principal point and
// distortion against the nominal camera.
struct CameraState {
    Eigen::Matrix3d rotation;
    double focalScale = 0;
    Eigen::Vector2d principal = Eigen::Vector2d::Zero();
    std::array<double, 5> distortion{};
};

Camera applied(const Camera& nominal, const CameraState& s)
{
    Camera c = nominal;
    c.rotation = s.rotation;
    c.fx = nominal.fx * (1 + s.focalScale);
    c.fy = nominal.fy * (1 + s.focalScale);
    c.cx = nominal.cx + s.principal.x();
    c.cy = nominal.cy + s.principal.y();
    for (std::size_t i = 0; i < 5; ++i)
        c.distortion[i] = nominal.distortion[i] + s.distortion[i];
    return c;
}

Eigen::Matrix3d smallRotation(const Eigen::Vector3d& w)
{
    const double angle = w.norm();
    if (angle == 0)
        return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// State after the step `delta` (K entries) on parameter j.
void step(CameraState& s, const double* delta)
{
    s.rotation = smallRotation({delta[kRot], delta[kRot + 1], delta[kRot + 2]}) * s.rotation;
    // Re-orthonormalise (the rotation is composed once per accepted step).
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(s.rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
    s.rotation = svd.matrixU() * svd.matrixV().transpose();
    s.focalScale += delta[kFocal];
    s.principal += Eigen::Vector2d(delta[kPrincipal], delta[kPrincipal + 1]);
    for (int i = 0; i < 5; ++i)
        s.distortion[std::size_t(i)] += delta[kDistortion + i];
}

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& r)
{
    const Eigen::AngleAxisd aa(r);
    return aa.axis() * aa.angle();
}

// One scene direction seen by cameras a and b.
struct Point {
    unsigned a = 0, b = 0;
    Eigen::Vector2d pa, pb;
    Eigen::Vector3d direction;
    std::size_t pair = 0; // index into the report's pairs
};

Eigen::Matrix<double, 3, 2> tangentBasis(const Eigen::Vector3d& d)
{
    const Eigen::Vector3d helper = std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    Eigen::Matrix<double, 3, 2> t;
    t.col(0) = d.cross(helper).normalized();
    t.col(1) = d.cross(t.col(0));
    return t;
}

// The linearisation of one point: the Jacobians of its two residuals.
struct Linearised {
    bool valid = false;
    Eigen::Vector2d ra = Eigen::Vector2d::Zero(), rb = Eigen::Vector2d::Zero();
    double wa = 0, wb = 0; // robust weights
    Eigen::Matrix<double, 2, K> ja = Eigen::Matrix<double, 2, K>::Zero(), jb = Eigen::Matrix<double, 2, K>::Zero();
    Eigen::Matrix2d pa = Eigen::Matrix2d::Zero(), pb = Eigen::Matrix2d::Zero(); // against the point's tangent step
    Eigen::Matrix<double, 3, 2> tangent = Eigen::Matrix<double, 3, 2>::Zero();
};

// The point's 2x2 block of the normal equations, damped (Marquardt) and kept invertible.
Eigen::Matrix2d pointHessian(const Linearised& l, double lambda)
{
    Eigen::Matrix2d h = l.wa * l.pa.transpose() * l.pa + l.wb * l.pb.transpose() * l.pb;
    h.diagonal() *= 1 + lambda;
    h.diagonal().array() += 1e-12;
    return h;
}

double huber(double r, double delta) { return r <= delta ? r * r : 2 * delta * r - delta * delta; }
double huberWeight(double r, double delta) { return r <= delta ? 1.0 : delta / r; }

class Adjustment {
public:
    Adjustment(const Rig& nominal, std::vector<Point> points, const CalibrationOptions& options,
               std::vector<std::array<bool, K>> active)
        : nominal_(nominal), points_(std::move(points)), options_(options), active_(std::move(active))
    {
        states_.resize(nominal.cameras.size());
        for (std::size_t c = 0; c < states_.size(); ++c)
            states_[c].rotation = nominal.cameras[c].rotation;
        cameras_ = nominal.cameras;
        rotationActive_ = false;
        for (const auto& a : active_)
            rotationActive_ = rotationActive_ || a[kRot];
    }

    const std::vector<CameraState>& states() const { return states_; }
    const std::vector<Camera>& cameras() const { return cameras_; }
    const std::vector<Point>& points() const { return points_; }
    int iterations() const { return iterations_; }

    Status run()
    {
        double lambda = 1e-3;
        double cost = totalCost(states_, cameras_, points_);
        for (iterations_ = 0; iterations_ < options_.maxIterations; ++iterations_) {
            linearise();
            bool accepted = false;
            for (int attempt = 0; attempt < 12 && !accepted; ++attempt) {
                std::vector<CameraState> states = states_;
                std::vector<Point> points = points_;
                double largest = 0;
                if (!solveStep(lambda, states, points, largest)) {
                    lambda *= 10;
                    continue;
                }
                std::vector<Camera> cameras(states.size());
                for (std::size_t c = 0; c < states.size(); ++c)
                    cameras[c] = applied(nominal_.cameras[c], states[c]);
                const double next = totalCost(states, cameras, points);
                if (std::isfinite(next) && next < cost) {
                    const double gain = (cost - next) / std::max(cost, 1e-300);
                    states_ = std::move(states);
                    points_ = std::move(points);
                    cameras_ = std::move(cameras);
                    cost = next;
                    lambda = std::max(lambda / 3, 1e-9);
                    accepted = true;
                    // Converged: a millionth of the cost, or a step that moves no parameter by
                    // more than its resolution (kStepResolution: the cost falls only slowly
                    // when a few matches sit in the Huber loss's linear part).
                    if (gain < 1e-6 || largest < 1)
                        return ok();
                } else {
                    lambda *= 4;
                }
            }
            if (!accepted)
                return ok(); // no step lowers the cost: a minimum (to the precision of the derivatives)
        }
        return ok();
    }

    // Covariance of the camera parameters (K per camera) at the current state, scaled by the
    // residual variance; rows of inactive parameters are zero.
    Eigen::MatrixXd covariance(double& sigma2)
    {
        linearise();
        Eigen::MatrixXd h;
        Eigen::VectorXd g;
        reduced(0, h, g);
        double sum = 0;
        std::size_t residuals = 0;
        for (const auto& l : lin_)
            if (l.valid) {
                sum += l.wa * l.ra.squaredNorm() + l.wb * l.rb.squaredNorm();
                residuals += 4;
            }
        std::size_t params = 2 * points_.size();
        for (const auto& a : active_)
            params += std::size_t(std::count(a.begin(), a.end(), true));
        sigma2 = residuals > params ? sum / double(residuals - params) : 0;
        Eigen::MatrixXd cov = h.ldlt().solve(Eigen::MatrixXd::Identity(h.rows(), h.cols())) * sigma2;
        for (Eigen::Index i = 0; i < cov.rows(); ++i)
            if (!active_[std::size_t(i / K)][std::size_t(i % K)])
                cov(i, i) = 0;
        return cov;
    }

private:
    double gaugeWeight() const { return 1e3 / double(states_.size()); }

    static double priorSigma(int k) { return k == kFocal ? kFocalPrior : kDistortionPrior; }
    static double value(const CameraState& s, int k)
    {
        return k == kFocal ? s.focalScale : s.distortion[std::size_t(k - kDistortion)];
    }

    Eigen::Vector3d meanCorrection(const std::vector<CameraState>& states) const
    {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (std::size_t c = 0; c < states.size(); ++c)
            sum += rotationVector(states[c].rotation * nominal_.cameras[c].rotation.transpose());
        return sum;
    }

    double totalCost(const std::vector<CameraState>& states, const std::vector<Camera>& cameras,
                     const std::vector<Point>& points) const
    {
        double cost = 0;
        for (const auto& p : points) {
            auto ra = residual(cameras[p.a], p.direction, p.pa);
            auto rb = residual(cameras[p.b], p.direction, p.pb);
            if (!ra || !rb) {
                cost += 2 * huber(50, options_.huberPx); // a point that left a camera's model: a large, finite cost
                continue;
            }
            cost += huber(ra->norm(), options_.huberPx) + huber(rb->norm(), options_.huberPx);
        }
        if (rotationActive_)
            cost += (gaugeWeight() * meanCorrection(states)).squaredNorm();
        for (std::size_t c = 0; c < states.size(); ++c)
            for (int k = kFocal; k < K; ++k)
                if (active_[c][std::size_t(k)] && k != kPrincipal && k != kPrincipal + 1) {
                    const double r = value(states[c], k) / priorSigma(k);
                    cost += r * r;
                }
        return cost;
    }

    // Jacobian of camera c's residual for `direction` against its K parameters (columns of
    // inactive ones zero); forward differences.
    bool cameraJacobian(std::size_t c, const Eigen::Vector3d& direction, const Eigen::Vector2d& pixel,
                        const Eigen::Vector2d& r0, Eigen::Matrix<double, 2, K>& j)
    {
        j.setZero();
        const Camera& base = cameras_[c];
        Camera& probe = scratch_;
        probe = base;
        for (int k = 0; k < K; ++k) {
            if (!active_[c][std::size_t(k)])
                continue;
            double h = 0;
            if (k < kFocal) {
                h = 1e-7;
                Eigen::Vector3d w = Eigen::Vector3d::Zero();
                w[k] = h;
                probe.rotation = smallRotation(w) * base.rotation;
            } else if (k == kFocal) {
                h = 1e-7;
                probe.fx = base.fx + nominal_.cameras[c].fx * h;
                probe.fy = base.fy + nominal_.cameras[c].fy * h;
            } else if (k < kDistortion) {
                h = 1e-5;
                (k == kPrincipal ? probe.cx : probe.cy) += h;
            } else {
                h = 1e-7;
                probe.distortion[std::size_t(k - kDistortion)] += h;
            }
            auto r = residual(probe, direction, pixel);
            probe.rotation = base.rotation;
            probe.fx = base.fx;
            probe.fy = base.fy;
            probe.cx = base.cx;
            probe.cy = base.cy;
            probe.distortion = base.distortion;
            if (!r)
                return false;
            j.col(k) = (*r - r0) / h;
        }
        return true;
    }

    bool pointJacobian(const Camera& camera, const Eigen::Vector3d& d, const Eigen::Matrix<double, 3, 2>& t,
                       const Eigen::Vector2d& pixel, const Eigen::Vector2d& r0, Eigen::Matrix2d& j) const
    {
        constexpr double h = 1e-7;
        for (int k = 0; k < 2; ++k) {
            auto r = residual(camera, (d + h * t.col(k)).normalized(), pixel);
            if (!r)
                return false;
            j.col(k) = (*r - r0) / h;
        }
        return true;
    }

    void linearise()
    {
        lin_.assign(points_.size(), {});
        for (std::size_t i = 0; i < points_.size(); ++i) {
            const Point& p = points_[i];
            Linearised& l = lin_[i];
            auto ra = residual(cameras_[p.a], p.direction, p.pa);
            auto rb = residual(cameras_[p.b], p.direction, p.pb);
            if (!ra || !rb)
                continue;
            l.ra = *ra;
            l.rb = *rb;
            l.tangent = tangentBasis(p.direction);
            if (!cameraJacobian(p.a, p.direction, p.pa, l.ra, l.ja) || !cameraJacobian(p.b, p.direction, p.pb, l.rb, l.jb) ||
                !pointJacobian(cameras_[p.a], p.direction, l.tangent, p.pa, l.ra, l.pa) ||
                !pointJacobian(cameras_[p.b], p.direction, l.tangent, p.pb, l.rb, l.pb))
                continue;
            l.wa = huberWeight(l.ra.norm(), options_.huberPx);
            l.wb = huberWeight(l.rb.norm(), options_.huberPx);
            l.valid = true;
        }
    }

    // One point's blocks of the elimination, kept for its back-substitution.
    struct PointBlocks {
        Eigen::Matrix2d inv;                 // the point's damped Hessian, inverted
        Eigen::Vector2d gp;                  // its gradient
        Eigen::Matrix<double, K, 2> hap, hbp; // its coupling to cameras a and b
    };

    // The camera system with the points eliminated (Schur complement), damped by lambda;
    // `blocks` (when given) receives each valid point's blocks.
    void reduced(double lambda, Eigen::MatrixXd& h, Eigen::VectorXd& g,
                 std::vector<PointBlocks>* blocks = nullptr) const
    {
        if (blocks)
            blocks->resize(points_.size());
        const Eigen::Index n = Eigen::Index(states_.size()) * K;
        h = Eigen::MatrixXd::Zero(n, n);
        g = Eigen::VectorXd::Zero(n);
        for (std::size_t i = 0; i < points_.size(); ++i) {
            const Linearised& l = lin_[i];
            if (!l.valid)
                continue;
            const Eigen::Index a = Eigen::Index(points_[i].a) * K, b = Eigen::Index(points_[i].b) * K;
            const Eigen::Matrix2d hpp = pointHessian(l, lambda);
            const Eigen::Vector2d gp = l.wa * l.pa.transpose() * l.ra + l.wb * l.pb.transpose() * l.rb;
            const Eigen::Matrix<double, K, 2> hap = l.wa * l.ja.transpose() * l.pa;
            const Eigen::Matrix<double, K, 2> hbp = l.wb * l.jb.transpose() * l.pb;
            const Eigen::Matrix2d inv = hpp.inverse();
            if (blocks)
                (*blocks)[i] = {inv, gp, hap, hbp};
            h.block<K, K>(a, a) += l.wa * l.ja.transpose() * l.ja - hap * inv * hap.transpose();
            h.block<K, K>(b, b) += l.wb * l.jb.transpose() * l.jb - hbp * inv * hbp.transpose();
            const Eigen::Matrix<double, K, K> ab = -hap * inv * hbp.transpose();
            h.block<K, K>(a, b) += ab;
            h.block<K, K>(b, a) += ab.transpose();
            g.segment<K>(a) += l.wa * l.ja.transpose() * l.ra - hap * inv * gp;
            g.segment<K>(b) += l.wb * l.jb.transpose() * l.rb - hbp * inv * gp;
        }
        if (rotationActive_) {
            // The gauge: residual W * sum of the rotation corrections, Jacobian W per camera.
            const double w = gaugeWeight();
            const Eigen::Vector3d r = w * meanCorrection(states_);
            for (std::size_t c = 0; c < states_.size(); ++c) {
                for (std::size_t d = 0; d < states_.size(); ++d)
                    h.block<3, 3>(Eigen::Index(c) * K, Eigen::Index(d) * K) += w * w * Eigen::Matrix3d::Identity();
                g.segment<3>(Eigen::Index(c) * K) += w * r;
            }
        }
        // The prior on the lens (a CAD or data-sheet value is not far off): focal and distortion
        // held near the nominal with a standard deviation of kFocalPrior and kDistortionPrior, a
        // weak pull that well-observed cameras do not feel and that keeps a camera with a narrow
        // overlap from trading focal length against distortion.
        for (std::size_t c = 0; c < states_.size(); ++c)
            for (int k = kFocal; k < K; ++k)
                if (k != kPrincipal && k != kPrincipal + 1) {
                    const Eigen::Index i = Eigen::Index(c) * K + k;
                    const double w = 1 / (priorSigma(k) * priorSigma(k));
                    h(i, i) += w;
                    g(i) += w * value(states_[c], k);
                }
        for (Eigen::Index i = 0; i < n; ++i) {
            if (!active_[std::size_t(i / K)][std::size_t(i % K)]) {
                h.row(i).setZero();
                h.col(i).setZero();
                h(i, i) = 1;
                g(i) = 0;
            } else {
                h(i, i) *= 1 + lambda;
            }
        }
    }

    // `largest`: the step's largest parameter change in units of kStepResolution.
    bool solveStep(double lambda, std::vector<CameraState>& states, std::vector<Point>& points, double& largest) const
    {
        Eigen::MatrixXd h;
        Eigen::VectorXd g;
        std::vector<PointBlocks> blocks;
        reduced(lambda, h, g, &blocks);
        const Eigen::LDLT<Eigen::MatrixXd> ldlt(h);
        if (ldlt.info() != Eigen::Success)
            return false;
        const Eigen::VectorXd delta = ldlt.solve(-g);
        if (!delta.allFinite())
            return false;
        largest = 0;
        for (Eigen::Index i = 0; i < delta.size(); ++i)
            largest = std::max(largest, std::abs(delta[i]) / kStepResolution[std::size_t(i % K)]);
        for (std::size_t c = 0; c < states.size(); ++c)
            step(states[c], delta.data() + Eigen::Index(c) * K);
        for (std::size_t i = 0; i < points.size(); ++i) {
            const Linearised& l = lin_[i];
            if (!l.valid)
                continue;
            const Eigen::Index a = Eigen::Index(points[i].a) * K, b = Eigen::Index(points[i].b) * K;
            const PointBlocks& pb = blocks[i];
            Eigen::Vector2d rhs = pb.gp;
            rhs += pb.hap.transpose() * delta.segment<K>(a);
            rhs += pb.hbp.transpose() * delta.segment<K>(b);
            const Eigen::Vector2d dp = -pb.inv * rhs;
            points[i].direction = (points[i].direction + l.tangent * dp).normalized();
        }
        return true;
    }

    const Rig& nominal_;
    std::vector<Point> points_;
    CalibrationOptions options_;
    std::vector<std::array<bool, K>> active_;
    std::vector<CameraState> states_;
    std::vector<Camera> cameras_;
    std::vector<Linearised> lin_;
    Camera scratch_;
    bool rotationActive_ = false;
    int iterations_ = 0;
};

double rms(double sumSquares, std::size_t count) { return count ? std::sqrt(sumSquares / double(count)) : 0.0; }

} // namespace

std::vector<OverlapPair> overlappingPairs(const Rig& nominal, double minFraction)
{
    constexpr int gx = 32, gy = 24;
    // Fraction of a's sensor samples (inside its field of view) that b images.
    auto covered = [](const Camera& a, const Camera& b) {
        std::size_t inside = 0, seen = 0;
        for (int j = 0; j < gy; ++j)
            for (int i = 0; i < gx; ++i) {
                const Eigen::Vector2d pixel((i + 0.5) * (a.width - 1) / gx, (j + 0.5) * (a.height - 1) / gy);
                const Eigen::Vector3d d = a.unproject(pixel);
                if (!d.allFinite() || !a.inFieldOfView(d))
                    continue;
                ++inside;
                if (!b.inFieldOfView(d))
                    continue;
                auto q = b.project(d);
                if (q && b.inSensor(*q))
                    ++seen;
            }
        return inside ? double(seen) / double(inside) : 0.0;
    };
    std::vector<OverlapPair> pairs;
    for (unsigned a = 0; a < nominal.cameras.size(); ++a)
        for (unsigned b = a + 1; b < nominal.cameras.size(); ++b) {
            const Camera& ca = nominal.cameras[a];
            const Camera& cb = nominal.cameras[b];
            if (angleDeg(ca.opticalAxis(), cb.opticalAxis()) >= (ca.fovRadians + cb.fovRadians) / 2 * kDeg)
                continue;
            const double f = std::max(covered(ca, cb), covered(cb, ca));
            if (f >= minFraction)
                pairs.push_back({a, b, f});
        }
    return pairs;
}

SeamError seamError(const Rig& rig, const std::vector<PairMatches>& matches)
{
    SeamError e;
    double deg2 = 0, px2 = 0;
    std::size_t pxCount = 0;
    for (const auto& pm : matches) {
        const Camera& a = rig.cameras[pm.pair.a];
        const Camera& b = rig.cameras[pm.pair.b];
        for (const auto& m : pm.matches) {
            const Eigen::Vector3d da = a.unproject(m.pa);
            const Eigen::Vector3d db = b.unproject(m.pb);
            const double deg = angleDeg(da, db);
            deg2 += deg * deg;
            ++e.features;
            if (auto q = b.project(da)) {
                px2 += (*q - m.pb).squaredNorm();
                ++pxCount;
            }
        }
    }
    e.rmsDeg = rms(deg2, e.features);
    e.rmsPx = rms(px2, pxCount);
    return e;
}

Result<RigCalibration> calibrateRig(const Rig& nominal, const std::vector<PairMatches>& matches,
                                    const CalibrationOptions& options)
{
    const std::size_t n = nominal.cameras.size();
    RigCalibration result;
    // Pairs over all captures, with their inlier counts; a pair with fewer than
    // minMatchesPerPair is not used (its few matches are as likely wrong as right).
    for (const auto& pm : matches) {
        if (pm.pair.a >= n || pm.pair.b >= n || pm.pair.a == pm.pair.b)
            return fail(Errc::invalid_argument, "matches name a camera the rig does not have");
        auto it = std::find_if(result.pairs.begin(), result.pairs.end(),
                               [&](const PairReport& r) { return r.pair.a == pm.pair.a && r.pair.b == pm.pair.b; });
        if (it == result.pairs.end()) {
            result.pairs.push_back({pm.pair, 0, false, {}, {}});
            it = result.pairs.end() - 1;
        }
        it->matches += pm.matches.size();
    }
    std::vector<Point> points;
    std::vector<PairMatches> used;
    for (const auto& pm : matches) {
        auto it = std::find_if(result.pairs.begin(), result.pairs.end(),
                               [&](const PairReport& r) { return r.pair.a == pm.pair.a && r.pair.b == pm.pair.b; });
        it->used = it->matches >= options.minMatchesPerPair;
        if (!it->used)
            continue;
        used.push_back(pm);
        const Camera& ca = nominal.cameras[pm.pair.a];
        const Camera& cb = nominal.cameras[pm.pair.b];
        for (const auto& m : pm.matches)
            points.push_back({pm.pair.a, pm.pair.b, m.pa, m.pb, (ca.unproject(m.pa) + cb.unproject(m.pb)).normalized(),
                              std::size_t(it - result.pairs.begin())});
    }
    std::vector<std::size_t> seen(n, 0);
    for (const auto& p : points) {
        ++seen[p.a];
        ++seen[p.b];
    }
    std::vector<bool> unmatched(n, false);
    for (std::size_t c = 0; c < n; ++c) {
        if (seen[c] > 0)
            continue;
        std::string which;
        for (const auto& r : result.pairs)
            if (r.pair.a == c || r.pair.b == c)
                which += (which.empty() ? "" : ", ") + nominal.cameras[r.pair.a].id + "-" + nominal.cameras[r.pair.b].id +
                         " " + std::to_string(r.matches);
        if (which.empty())
            return fail(Errc::invalid_argument, "camera " + nominal.cameras[c].id +
                                                    " overlaps no other camera: it cannot be calibrated from overlaps");
        if (options.holdUnmatched) {
            unmatched[c] = true;
            continue;
        }
        return fail(Errc::refused, "too few matches for camera " + nominal.cameras[c].id + ": " + which + " (a pair needs " +
                                       std::to_string(options.minMatchesPerPair) + ")");
    }

    std::vector<std::array<bool, K>> active(n);
    for (std::size_t c = 0; c < n; ++c) {
        active[c].fill(false);
        for (int k = 0; k < 3; ++k)
            active[c][std::size_t(kRot + k)] = options.refine.rotation;
        active[c][kFocal] = options.refine.focal;
        active[c][kPrincipal] = active[c][kPrincipal + 1] = options.refine.principal;
        for (int k = 0; k < distortionCount(nominal.cameras[c].model); ++k)
            active[c][std::size_t(kDistortion + k)] = options.refine.distortion;
        if (unmatched[c])
            active[c].fill(false);
    }
    std::vector<bool> held(n, false);
    std::optional<Adjustment> adjustment;
    Eigen::MatrixXd cov;
    double sigma2 = 0;
    for (int pass = 0; pass < 2; ++pass) {
        adjustment.emplace(nominal, points, options, active);
        if (auto s = adjustment->run(); !s)
            return fail(s.error());
        cov = adjustment->covariance(sigma2);
        if (!options.refine.principal || pass == 1)
            break;
        bool again = false;
        for (std::size_t c = 0; c < n; ++c) {
            const Eigen::Index i = Eigen::Index(c) * K + kPrincipal;
            const double sigma = std::sqrt(std::max(cov(i, i), cov(i + 1, i + 1)));
            if (sigma > options.maxPrincipalSigmaPx) {
                held[c] = true;
                active[c][kPrincipal] = active[c][kPrincipal + 1] = false;
                again = true;
            }
        }
        if (!again)
            break;
    }
    result.iterations = adjustment->iterations();
    result.residualSigmaPx = std::sqrt(sigma2);
    result.rig = nominal;
    for (std::size_t c = 0; c < n; ++c)
        result.rig.cameras[c] = adjustment->cameras()[c];
    // Per camera figures.
    std::vector<double> sum2(n, 0);
    std::vector<std::size_t> count(n, 0);
    for (const auto& p : adjustment->points()) {
        auto ra = residual(result.rig.cameras[p.a], p.direction, p.pa);
        auto rb = residual(result.rig.cameras[p.b], p.direction, p.pb);
        if (ra) {
            sum2[p.a] += ra->squaredNorm();
            ++count[p.a];
        }
        if (rb) {
            sum2[p.b] += rb->squaredNorm();
            ++count[p.b];
        }
    }
    for (std::size_t c = 0; c < n; ++c) {
        const Camera& nom = nominal.cameras[c];
        const Camera& cal = result.rig.cameras[c];
        CameraCalibration cc;
        cc.id = nom.id;
        cc.observations = count[c];
        cc.rmsPx = rms(sum2[c], count[c]);
        cc.rotationDeg = rotationDifferenceDeg(nom.rotation, cal.rotation);
        cc.focalPercent = (cal.fx / nom.fx - 1) * 100;
        cc.principalPx = {cal.cx - nom.cx, cal.cy - nom.cy};
        const Eigen::Index i = Eigen::Index(c) * K;
        cc.sigmaRotationDeg = std::sqrt(std::max({cov(i, i), cov(i + 1, i + 1), cov(i + 2, i + 2), 0.0})) * kDeg;
        cc.sigmaFocalPercent = std::sqrt(std::max(cov(i + kFocal, i + kFocal), 0.0)) * 100;
        cc.sigmaPrincipalPx = std::sqrt(std::max({cov(i + kPrincipal, i + kPrincipal), cov(i + kPrincipal + 1, i + kPrincipal + 1), 0.0}));
        cc.principalHeld = held[c];
        cc.unmatched = unmatched[c];
        result.cameras.push_back(cc);
    }
    for (auto& r : result.pairs) {
        std::vector<PairMatches> one;
        for (const auto& pm : matches)
            if (pm.pair.a == r.pair.a && pm.pair.b == r.pair.b)
                one.push_back(pm);
        r.nominal = seamError(nominal, one);
        r.calibrated = seamError(result.rig, one);
    }
    result.seamNominal = seamError(nominal, used);
    result.seamCalibrated = seamError(result.rig, used);
    if (auto s = result.rig.validate(); !s)
        return fail(Errc::refused, "the calibrated rig does not validate: " + s.error().describe());
    return result;
}

TruthError compareToTruth(const Rig& rig, const Rig& truth)
{
    TruthError e;
    const std::size_t n = std::min(rig.cameras.size(), truth.cameras.size());
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (std::size_t c = 0; c < n; ++c)
        m += truth.cameras[c].rotation * rig.cameras[c].rotation.transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
    fix(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    const Eigen::Matrix3d q = svd.matrixU() * fix * svd.matrixV().transpose();
    e.commonRotationDeg = rotationDifferenceDeg(Eigen::Matrix3d::Identity(), q);
    for (std::size_t c = 0; c < n; ++c) {
        const Camera& r = rig.cameras[c];
        const Camera& t = truth.cameras[c];
        e.rotationDeg.push_back(rotationDifferenceDeg(r.rotation, t.rotation));
        e.rotationAlignedDeg.push_back(rotationDifferenceDeg(q * r.rotation, t.rotation));
        e.focalPercent.push_back(std::abs(r.fx / t.fx - 1) * 100);
        e.principalPx.push_back(std::hypot(r.cx - t.cx, r.cy - t.cy));
    }
    return e;
}

} // namespace camhead::calib
