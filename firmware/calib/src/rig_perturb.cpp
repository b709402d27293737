// Seeded perturbations of a rig (the emulator's truth rigs).
#include "camhead/calib/rig_perturb.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace camhead::calib {

namespace {

// SplitMix64: a generator whose numbers are the same on every platform and library (the
// standard distributions are not), so a seed names the same truth rig everywhere.
class Random {
public:
    explicit Random(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next()
    {
        std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    // Uniform in [0, 1).
    double unit() { return double(next() >> 11) * 0x1.0p-53; }
    // Uniform in [-1, 1).
    double symmetric() { return 2 * unit() - 1; }
    // Uniform on the unit sphere.
    Eigen::Vector3d direction()
    {
        const double z = symmetric();
        const double phi = 2 * std::numbers::pi * unit();
        const double r = std::sqrt(std::max(0.0, 1 - z * z));
        return {r * std::cos(phi), r * std::sin(phi), z};
    }

private:
    std::uint64_t state_;
};

int distortionTerms(LensModel model)
{
    switch (model) {
    case LensModel::pinhole: return 5;
    case LensModel::fisheye: return 4;
    default: return 2;
    }
}

} // namespace

double rotationDifferenceDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
    const Eigen::AngleAxisd delta(a.transpose() * b);
    return std::abs(delta.angle()) * 180 / std::numbers::pi;
}

Status checkTruthRig(const Rig& nominal, const Rig& truth, const std::string& source)
{
    if (truth.cameras.size() != nominal.cameras.size())
        return fail(Errc::mismatch, "truth rig " + source + " has " + std::to_string(truth.cameras.size()) +
                                        " cameras, the nominal rig " + std::to_string(nominal.cameras.size()));
    for (std::size_t i = 0; i < nominal.cameras.size(); ++i) {
        const auto& n = nominal.cameras[i];
        const auto& t = truth.cameras[i];
        if (t.width != n.width || t.height != n.height || t.model != n.model)
            return fail(Errc::mismatch, "truth rig " + source + ": camera " + std::to_string(i) + " (" + t.id +
                                            ") is not a " + std::to_string(n.width) + "x" +
                                            std::to_string(n.height) + " " + std::string(lensModelName(n.model)) +
                                            " camera like " + n.id + " of the nominal rig");
    }
    return ok();
}

Result<PerturbedRig> perturbRig(const Rig& nominal, const PerturbOptions& o)
{
    for (double v : {o.rotationDeg, o.positionMm, o.focalFraction, o.principalPx, o.distortion, o.vignetting,
                     o.gainFraction, o.colourFraction})
        if (!std::isfinite(v) || v < 0)
            return fail(Errc::invalid_argument, "perturb: amounts must be finite and not negative");
    if (o.rotationDeg > 45 || o.focalFraction >= 0.5 || o.gainFraction >= 0.5 || o.colourFraction >= 0.5)
        return fail(Errc::invalid_argument, "perturb: rotation above 45 degrees or focal, gain or colour change "
                                            "of 50 % or more is not a build tolerance");
    Random random(o.seed);
    PerturbedRig out;
    out.truth = nominal;
    out.truth.name = nominal.name + "-truth-" + std::to_string(o.seed);
    out.truth.description = "Truth rig: " + nominal.name + " perturbed with seed " + std::to_string(o.seed) +
                            " (camhead-calib perturb)";
    for (auto& camera : out.truth.cameras) {
        CameraPerturbation change;
        change.id = camera.id;
        change.axis = random.direction();
        change.rotationDeg = o.rotationDeg;
        // Every draw is made whatever the amounts (a seed gives the same draws), but a zero
        // amount leaves its field's bits alone: turning by an exact identity can still flip
        // the sign of a zero entry, which changes the calibration hash.
        const Eigen::Matrix3d turn =
            Eigen::AngleAxisd(o.rotationDeg * std::numbers::pi / 180, change.axis).toRotationMatrix();
        if (o.rotationDeg > 0)
            camera.rotation = turn * camera.rotation;
        const Eigen::Vector3d move = random.direction() * (o.positionMm * random.unit());
        if (o.positionMm > 0)
            camera.position += move / 1000;
        change.positionMm = move.norm();
        change.focalFraction = o.focalFraction * random.symmetric();
        if (o.focalFraction > 0) {
            camera.fx *= 1 + change.focalFraction;
            camera.fy *= 1 + change.focalFraction;
        }
        change.principalPx = {o.principalPx * random.symmetric(), o.principalPx * random.symmetric()};
        if (o.principalPx > 0) {
            camera.cx += change.principalPx.x();
            camera.cy += change.principalPx.y();
        }
        for (int i = 0; i < distortionTerms(camera.model); ++i) {
            const double d = o.distortion * random.symmetric();
            if (o.distortion > 0)
                camera.distortion[std::size_t(i)] += d;
        }
        for (auto& v : camera.vignetting) {
            const double d = o.vignetting * random.symmetric();
            if (o.vignetting > 0)
                v += d;
        }
        out.changes.push_back(change);
    }
    // The photometric draws after every geometric one, so adding them left the geometry a seed
    // gives unchanged.
    for (std::size_t i = 0; i < out.truth.cameras.size(); ++i) {
        auto& camera = out.truth.cameras[i];
        auto& change = out.changes[i];
        change.gainFraction = o.gainFraction * random.symmetric();
        if (o.gainFraction > 0)
            camera.gain *= 1 + change.gainFraction;
        for (std::size_t c = 0; c < 3; ++c) {
            change.colourFraction[c] = o.colourFraction * random.symmetric();
            if (o.colourFraction > 0)
                camera.colour[c] *= 1 + change.colourFraction[c];
        }
    }
    if (auto s = out.truth.validate(); !s) {
        Error error = s.error();
        return fail(error.context("perturb: the truth rig is not a valid rig: "));
    }
    return out;
}

} // namespace camhead::calib
