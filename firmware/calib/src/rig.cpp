// Rig validation and the calibration hash.
#include "camhead/calib/rig.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

namespace camhead::calib {

namespace {

class Fnv1a {
public:
    void bytes(const void* data, std::size_t size)
    {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < size; ++i) {
            hash_ ^= p[i];
            hash_ *= 0x100000001b3ULL;
        }
    }
    void number(double value)
    {
        const auto bits = std::bit_cast<std::uint64_t>(value);
        for (int i = 0; i < 8; ++i) {
            const auto byte = static_cast<unsigned char>(bits >> (8 * i));
            bytes(&byte, 1);
        }
    }
    void integer(std::int64_t value) { number(static_cast<double>(value)); }
    std::uint64_t value() const { return hash_; }

private:
    std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

// A number in an error message: 6 significant digits ("1e+300", not 300 digits).
std::string text(double value)
{
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", value);
    return buffer;
}

std::string cameraLabel(const Camera& camera, std::size_t index)
{
    return "camera \"" + camera.id + "\" (cameras[" + std::to_string(index) + "])";
}

Status validateCamera(const Camera& c, const std::string& label)
{
    auto bad = [&](const std::string& field, const std::string& what) {
        return fail(Errc::invalid_argument, label + ": " + field + ": " + what);
    };
    if (c.id.empty())
        return bad("id", "empty");
    auto finite = [](double v) { return std::isfinite(v); };
    const std::pair<const char*, double> scalars[] = {
        {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}};
    for (const auto& [field, value] : scalars)
        if (!finite(value))
            return bad(field, "not a finite number");
    for (std::size_t i = 0; i < c.distortion.size(); ++i)
        if (!finite(c.distortion[i]))
            return bad("distortion[" + std::to_string(i) + "]", "not a finite number");
    for (std::size_t i = 0; i < c.vignetting.size(); ++i)
        if (!finite(c.vignetting[i]))
            return bad("vignetting[" + std::to_string(i) + "]", "not a finite number");
    if (!finite(c.gain))
        return bad("gain", "not a finite number");
    for (std::size_t i = 0; i < c.colour.size(); ++i)
        if (!finite(c.colour[i]))
            return bad("colour[" + std::to_string(i) + "]", "not a finite number");
    if (!c.rotation.allFinite())
        return bad("rotation", "not finite");
    if (!c.position.allFinite())
        return bad("position", "not finite");
    if (c.width <= 0 || c.height <= 0 || c.width > Rig::kMaxSensorSide ||
        c.height > Rig::kMaxSensorSide)
        return bad("resolution", std::to_string(c.width) + "x" + std::to_string(c.height) +
                                     " is not between 1 and 65535 on each side");
    const double longerSide = std::max(c.width, c.height);
    const double minFocal = Rig::kMinFocalPerSide * longerSide;
    const double maxFocal = Rig::kMaxFocalPerSide * longerSide;
    for (const auto& [field, value] : {std::pair{"fx", c.fx}, std::pair{"fy", c.fy}}) {
        if (value <= 0)
            return bad(field, text(value) + " is not a positive focal length");
        if (value < minFocal || value > maxFocal)
            return bad(field, text(value) + " pixels is outside " + text(minFocal) + " to " +
                                  text(maxFocal) + " (" + text(Rig::kMinFocalPerSide) + " to " +
                                  text(Rig::kMaxFocalPerSide) + " times the sensor's " +
                                  text(longerSide) + " pixels)");
    }
    if (c.cx < 0 || c.cx > c.width)
        return bad("cx", text(c.cx) + " is off the sensor (0.." + std::to_string(c.width) + ")");
    if (c.cy < 0 || c.cy > c.height)
        return bad("cy", text(c.cy) + " is off the sensor (0.." + std::to_string(c.height) + ")");
    for (std::size_t i = 0; i < c.distortion.size(); ++i)
        if (std::abs(c.distortion[i]) > Rig::kMaxDistortion)
            return bad("distortion[" + std::to_string(i) + "]",
                       text(c.distortion[i]) + " is outside -" + text(Rig::kMaxDistortion) +
                           " to " + text(Rig::kMaxDistortion));
    for (std::size_t i = 0; i < c.vignetting.size(); ++i)
        if (std::abs(c.vignetting[i]) > Rig::kMaxVignetting)
            return bad("vignetting[" + std::to_string(i) + "]",
                       text(c.vignetting[i]) + " is outside -" + text(Rig::kMaxVignetting) +
                           " to " + text(Rig::kMaxVignetting));
    if (c.gain < Rig::kMinPhotometricGain || c.gain > Rig::kMaxPhotometricGain)
        return bad("gain", text(c.gain) + " is outside " + text(Rig::kMinPhotometricGain) + " to " +
                               text(Rig::kMaxPhotometricGain));
    for (std::size_t i = 0; i < c.colour.size(); ++i)
        if (c.colour[i] < Rig::kMinPhotometricGain || c.colour[i] > Rig::kMaxPhotometricGain)
            return bad("colour[" + std::to_string(i) + "]", text(c.colour[i]) + " is outside " +
                                                                text(Rig::kMinPhotometricGain) + " to " +
                                                                text(Rig::kMaxPhotometricGain));
    if (c.position.stableNorm() > Rig::kMaxPositionMetres) // stableNorm: 1e300 does not overflow
        return bad("position", text(c.position.stableNorm()) + " m from the rig centre, more than " +
                                   text(Rig::kMaxPositionMetres) + " m");
    const double error = (c.rotation.transpose() * c.rotation - Eigen::Matrix3d::Identity())
                             .cwiseAbs()
                             .maxCoeff();
    if (error > Rig::kRotationTolerance)
        return bad("rotation", "not orthonormal (max |R^T R - I| = " + std::to_string(error) +
                                   ", tolerance 1e-6)");
    if (c.rotation.determinant() < 0)
        return bad("rotation", "is a reflection (determinant -1), not a rotation");
    if (!finite(c.fovRadians))
        return bad("fov", "not a finite number");
    const double maxFov = c.model == LensModel::pinhole ? std::numbers::pi : 2 * std::numbers::pi;
    if (c.fovRadians <= 0 || c.fovRadians >= maxFov)
        return bad("fov", text(c.fovRadians * 180 / std::numbers::pi) +
                              " degrees is outside (0, " +
                              (c.model == LensModel::pinhole ? "180" : "360") + ") for a " +
                              std::string(lensModelName(c.model)) + " lens");
    return ok();
}

} // namespace

Status Rig::validate() const
{
    if (cameras.empty())
        return fail(Errc::invalid_argument, "rig \"" + name + "\": no cameras");
    std::set<std::string> ids;
    for (std::size_t i = 0; i < cameras.size(); ++i) {
        const auto label = cameraLabel(cameras[i], i);
        if (auto status = validateCamera(cameras[i], label); !status)
            return status;
        if (!ids.insert(cameras[i].id).second)
            return fail(Errc::invalid_argument, label + ": id: used by an earlier camera");
    }
    return ok();
}

std::uint64_t Rig::calibrationHash() const
{
    Fnv1a hash;
    hash.integer(static_cast<std::int64_t>(cameras.size()));
    for (const auto& c : cameras) {
        hash.bytes(c.id.data(), c.id.size());
        hash.integer(static_cast<std::int64_t>(c.model));
        hash.integer(c.width);
        hash.integer(c.height);
        for (double v : {c.fx, c.fy, c.cx, c.cy, c.fovRadians})
            hash.number(v);
        for (double v : c.distortion)
            hash.number(v);
        for (int i = 0; i < 9; ++i)
            hash.number(c.rotation(i / 3, i % 3));
        for (int i = 0; i < 3; ++i)
            hash.number(c.position[i]);
        for (double v : c.vignetting)
            hash.number(v);
        // The gain shapes the LUT's contribution gains; hashed only when it is not 1, so a rig
        // without photometric keys keeps the hash its LUTs carry. The colour is in no LUT.
        if (c.gain != 1)
            hash.number(c.gain);
    }
    return hash.value();
}

bool Rig::isSensorSide(double value)
{
    return std::isfinite(value) && value == std::floor(value) && value >= 1 &&
           value <= kMaxSensorSide;
}

bool Rig::isRotationAngle(double degrees)
{
    return std::isfinite(degrees) && std::abs(degrees) <= kMaxRotationDegrees;
}

Rig Rig::downscaled(int divisor) const
{
    Rig out = *this;
    for (auto& c : out.cameras) {
        c.width /= divisor;
        c.height /= divisor;
        c.fx /= divisor;
        c.fy /= divisor;
        c.cx = (c.cx + 0.5) / divisor - 0.5;
        c.cy = (c.cy + 0.5) / divisor - 0.5;
    }
    return out;
}

const Camera* Rig::find(const std::string& id) const
{
    for (const auto& camera : cameras)
        if (camera.id == id)
            return &camera;
    return nullptr;
}

} // namespace camhead::calib
