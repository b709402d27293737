// Camera models: projection and unprojection for pinhole, equidistant fisheye and f-theta lenses.
#include "camhead/calib/camera.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace camhead::calib {

namespace {

constexpr int kNewtonIterations = 50;
constexpr double kNewtonTolerance = 1e-15;

// Coefficients of the polynomial on theta of the fisheye and f-theta models.
[[gnu::always_inline]] inline std::array<double, 4> thetaCoefficients(const Camera& camera)
{
    if (camera.model == LensModel::ftheta)
        return {camera.distortion[0], camera.distortion[1], 0.0, 0.0};
    return {camera.distortion[0], camera.distortion[1], camera.distortion[2],
            camera.distortion[3]};
}

// theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) and its slope.
[[gnu::always_inline]] inline double distortTheta(const std::array<double, 4>& k, double theta, double& slope)
{
    const double t2 = theta * theta;
    const double t4 = t2 * t2;
    const double t6 = t4 * t2;
    const double t8 = t4 * t4;
    slope = 1 + 3 * k[0] * t2 + 5 * k[1] * t4 + 7 * k[2] * t6 + 9 * k[3] * t8;
    return theta * (1 + k[0] * t2 + k[1] * t4 + k[2] * t6 + k[3] * t8);
}

// atan(t) for t in [0, 1]: Cephes' rational approximation after reducing
// t > 0.66 through atan(t) = pi/4 + atan((t - 1) / (t + 1)); within 5e-16 rad
// of the correctly rounded value, about a third cheaper than libm's atan2 and
// the same on every target (plain IEEE arithmetic, no FMA contraction in ISO C++).
[[gnu::always_inline]] inline double atanUnit(double t)
{
    constexpr double p0 = -8.750608600031904122785e-1, p1 = -1.615753718733365076637e1,
                     p2 = -7.500855792314704667340e1, p3 = -1.228866684490136173410e2,
                     p4 = -6.485021904942025371773e1;
    constexpr double q0 = 2.485846490142306297962e1, q1 = 1.650270098316988542046e2,
                     q2 = 4.328810604912902668951e2, q3 = 4.853903996359136964868e2,
                     q4 = 1.945506571482613964425e2;
    constexpr double moreBits = 6.123233995736765886130e-17; // pi/4 - double(pi/4), halved below
    double base = 0, x = t, more = 0;
    if (t > 0.66) {
        base = std::numbers::pi / 4;
        x = (t - 1) / (t + 1);
        more = 0.5 * moreBits;
    }
    const double z = x * x;
    const double p = (((p0 * z + p1) * z + p2) * z + p3) * z + p4;
    const double q = ((((z + q0) * z + q1) * z + q2) * z + q3) * z + q4;
    return base + (x + x * (z * p / q) + more);
}

// The angle of (x, y) for y >= 0, in [0, pi]: the off-axis angle of a ray.
[[gnu::always_inline]] inline double angleFromAxis(double y, double x)
{
    const double ax = std::abs(x);
    const double a = y <= ax ? atanUnit(y / ax) : std::numbers::pi / 2 - atanUnit(ax / y);
    return x < 0 ? std::numbers::pi - a : a;
}

} // namespace

std::string_view lensModelName(LensModel model)
{
    switch (model) {
    case LensModel::pinhole: return "pinhole";
    case LensModel::fisheye: return "fisheye";
    case LensModel::ftheta: return "ftheta";
    }
    return "?";
}

std::optional<LensModel> lensModelFromName(std::string_view name)
{
    if (name == "pinhole")
        return LensModel::pinhole;
    if (name == "fisheye")
        return LensModel::fisheye;
    if (name == "ftheta")
        return LensModel::ftheta;
    return std::nullopt;
}

// Inlined into the projections: the LUT builder projects millions of directions.
[[gnu::always_inline]] inline std::optional<Eigen::Vector2d> Camera::distort(const Eigen::Vector3d& ray) const
{
    if (model == LensModel::pinhole) {
        if (ray.z() <= 1e-9 * ray.norm())
            return std::nullopt;
        const double a = ray.x() / ray.z();
        const double b = ray.y() / ray.z();
        const double r2 = a * a + b * b;
        const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2],
                     p2 = distortion[3], k3 = distortion[4];
        // Past the first turning point of r (1 + k1 r^2 + ...) the model folds
        // back and would image the same pixel twice.
        if (1 + 3 * k1 * r2 + 5 * k2 * r2 * r2 + 7 * k3 * r2 * r2 * r2 <= 0)
            return std::nullopt;
        const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
        return Eigen::Vector2d(a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a),
                               b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b);
    }
    const double rho = std::sqrt(ray.x() * ray.x() + ray.y() * ray.y());
    if (rho < 1e-300)
        return ray.z() > 0 ? std::optional<Eigen::Vector2d>(Eigen::Vector2d::Zero())
                           : std::nullopt;
    const double theta = angleFromAxis(rho, ray.z());
    double slope = 0;
    const double thetaD = distortTheta(thetaCoefficients(*this), theta, slope);
    if (slope <= 0)
        return std::nullopt;
    return Eigen::Vector2d(thetaD * ray.x() / rho, thetaD * ray.y() / rho);
}

std::optional<Eigen::Vector2d> Camera::projectCameraFrame(const Eigen::Vector3d& ray) const
{
    const auto normalized = distort(ray);
    if (!normalized)
        return std::nullopt;
    return Eigen::Vector2d(fx * normalized->x() + cx, fy * normalized->y() + cy);
}

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& direction) const
{
    const Eigen::Vector3d ray = rotation.transpose() * direction;
    const auto normalized = distort(ray);
    if (!normalized)
        return std::nullopt;
    return Eigen::Vector2d(fx * normalized->x() + cx, fy * normalized->y() + cy);
}

Eigen::Vector3d Camera::unprojectCameraFrame(const Eigen::Vector2d& pixel) const
{
    const double xd = (pixel.x() - cx) / fx;
    const double yd = (pixel.y() - cy) / fy;
    if (model == LensModel::pinhole) {
        const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2],
                     p2 = distortion[3], k3 = distortion[4];
        double a = xd, b = yd;
        for (int i = 0; i < kNewtonIterations; ++i) {
            const double r2 = a * a + b * b;
            const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
            const double dRadial = k1 + 2 * k2 * r2 + 3 * k3 * r2 * r2;
            const double ex = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a) - xd;
            const double ey = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b - yd;
            const double jxa = radial + 2 * a * a * dRadial + 2 * p1 * b + 6 * p2 * a;
            const double jxb = 2 * a * b * dRadial + 2 * p1 * a + 2 * p2 * b;
            const double jyb = radial + 2 * b * b * dRadial + 6 * p1 * b + 2 * p2 * a;
            const double det = jxa * jyb - jxb * jxb;
            if (det == 0)
                break;
            const double da = (jyb * ex - jxb * ey) / det;
            const double db = (jxa * ey - jxb * ex) / det;
            a -= da;
            b -= db;
            if (std::abs(da) + std::abs(db) < kNewtonTolerance)
                break;
        }
        return Eigen::Vector3d(a, b, 1).normalized();
    }
    const double thetaD = std::hypot(xd, yd);
    if (thetaD < 1e-300)
        return Eigen::Vector3d::UnitZ();
    const auto k = thetaCoefficients(*this);
    double theta = thetaD;
    for (int i = 0; i < kNewtonIterations; ++i) {
        double slope = 0;
        const double step = (distortTheta(k, theta, slope) - thetaD) / slope;
        theta -= step;
        if (std::abs(step) < kNewtonTolerance)
            break;
    }
    const double s = std::sin(theta) / thetaD;
    return Eigen::Vector3d(xd * s, yd * s, std::cos(theta));
}

Eigen::Vector3d Camera::unproject(const Eigen::Vector2d& pixel) const
{
    return rotation * unprojectCameraFrame(pixel);
}

bool Camera::inFieldOfView(const Eigen::Vector3d& direction) const
{
    return direction.dot(opticalAxis()) > std::cos(fovRadians / 2);
}

double Camera::vignettingGain(const Eigen::Vector2d& pixel) const
{
    const double halfDiagonal2 = 0.25 * (double(width) * width + double(height) * height);
    const double rho2 = ((pixel.x() - cx) * (pixel.x() - cx) +
                         (pixel.y() - cy) * (pixel.y() - cy)) / halfDiagonal2;
    const double falloff =
        1 + rho2 * (vignetting[0] + rho2 * (vignetting[1] + rho2 * vignetting[2]));
    return 1.0 / std::max(falloff, 1e-3);
}

double Camera::sensorFieldOfView() const
{
    const double w = width - 1, h = height - 1;
    const std::array<Eigen::Vector2d, 8> border{
        Eigen::Vector2d(0, 0),     Eigen::Vector2d(w, 0),     Eigen::Vector2d(0, h),
        Eigen::Vector2d(w, h),     Eigen::Vector2d(w / 2, 0), Eigen::Vector2d(w / 2, h),
        Eigen::Vector2d(0, h / 2), Eigen::Vector2d(w, h / 2)};
    double widest = 0;
    for (const auto& point : border)
        widest = std::max(widest, std::acos(std::clamp(unprojectCameraFrame(point).z(), -1.0, 1.0)));
    return 2 * widest;
}

Eigen::Matrix3d Camera::rotationFromYawPitchRoll(double yaw, double pitch, double roll)
{
    // Looking along +x with z up: image right is -y, image down is -z.
    Eigen::Matrix3d level;
    level.col(0) = -Eigen::Vector3d::UnitY();
    level.col(1) = -Eigen::Vector3d::UnitZ();
    level.col(2) = Eigen::Vector3d::UnitX();
    return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()))
               .toRotationMatrix() *
           level * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

} // namespace camhead::calib
