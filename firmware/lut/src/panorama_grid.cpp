// Panorama grids: direction of each output pixel and its inverse.
#include "camhead/lut/panorama_grid.hpp"

#include "camhead/calib/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace camhead::lut {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kAngleSlack = 1e-12;

// The row's position along the grid's latitude coordinate (latitude, its
// sine or its tangent), and back.
double latitudeCoordinate(GridType type, double latitude)
{
    switch (type) {
    case GridType::cpd: return std::sin(latitude);
    case GridType::cylinder: return std::tan(latitude);
    default: return latitude;
    }
}

double latitudeFromCoordinate(GridType type, double coordinate)
{
    switch (type) {
    case GridType::cpd: return std::asin(std::clamp(coordinate, -1.0, 1.0));
    case GridType::cylinder: return std::atan(coordinate);
    default: return coordinate;
    }
}

} // namespace

std::string_view gridTypeName(GridType type)
{
    switch (type) {
    case GridType::equirect: return "equirect";
    case GridType::cpd: return "cpd";
    case GridType::cylinder: return "cylinder";
    case GridType::rectilinear: return "rectilinear";
    }
    return "?";
}

std::optional<GridType> gridTypeFromName(std::string_view name)
{
    for (auto type : {GridType::equirect, GridType::cpd, GridType::cylinder, GridType::rectilinear})
        if (gridTypeName(type) == name)
            return type;
    return std::nullopt;
}

GridParams PanoramaGrid::defaults(GridType type, int width, int height)
{
    GridParams p;
    p.type = type;
    p.width = width;
    p.height = height;
    p.lonMin = -kPi;
    p.lonMax = kPi;
    p.latMin = -kPi / 2;
    p.latMax = kPi / 2;
    if (type == GridType::cylinder && width > 0) {
        // Square pixels: a column spans 2 pi / W radians of the unit cylinder.
        const double halfHeight = kPi * height / width;
        p.latMax = std::atan(halfHeight);
        p.latMin = -p.latMax;
    }
    if (type == GridType::rectilinear)
        p.hfov = kPi / 2;
    return p;
}

PanoramaGrid::PanoramaGrid(const GridParams& params) : params_(params)
{
    if (params.type == GridType::rectilinear) {
        viewRotation_ = calib::Camera::rotationFromYawPitchRoll(params.yaw, params.pitch, params.roll);
        viewFocal_ = 0.5 * params.width / std::tan(params.hfov / 2);
    }
}

Result<PanoramaGrid> PanoramaGrid::create(const GridParams& p)
{
    auto bad = [](const std::string& what) {
        return fail(Errc::invalid_argument, "grid: " + what);
    };
    if (p.width < 1 || p.height < 1 || p.width > 65535 || p.height > 65535)
        return bad("size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                   " is not between 1 and 65535 on each side");
    for (double v : {p.lonMin, p.lonMax, p.latMin, p.latMax, p.yaw, p.pitch, p.roll, p.hfov})
        if (!std::isfinite(v))
            return bad("a parameter is not a finite number");
    if (p.type == GridType::rectilinear) {
        if (!(p.hfov > 0 && p.hfov < kPi))
            return bad("horizontal field of view " + std::to_string(p.hfov * 180 / kPi) +
                       " degrees is outside (0, 180)");
        return PanoramaGrid(p);
    }
    if (!(p.lonMin < p.lonMax) || p.lonMin < -kPi - kAngleSlack || p.lonMax > kPi + kAngleSlack)
        return bad("longitude range must be increasing within [-180, 180] degrees");
    if (!(p.latMin < p.latMax) || p.latMin < -kPi / 2 - kAngleSlack ||
        p.latMax > kPi / 2 + kAngleSlack)
        return bad("latitude range must be increasing within [-90, 90] degrees");
    if (p.type == GridType::cylinder && (p.latMin <= -kCylinderLatitudeLimit || p.latMax >= kCylinderLatitudeLimit))
        return bad("a cylinder cannot reach the poles: latitude range must be inside (-90, 90) degrees");
    return PanoramaGrid(p);
}

double PanoramaGrid::longitudeAt(double x) const
{
    return params_.lonMax - (params_.lonMax - params_.lonMin) * x / params_.width;
}

double PanoramaGrid::latitudeAt(double y) const
{
    const double top = latitudeCoordinate(params_.type, params_.latMax);
    const double bottom = latitudeCoordinate(params_.type, params_.latMin);
    return latitudeFromCoordinate(params_.type, top - (top - bottom) * y / params_.height);
}

Eigen::Vector3d PanoramaGrid::directionAt(double x, double y) const
{
    if (params_.type == GridType::rectilinear) {
        const Eigen::Vector3d ray(x - 0.5 * params_.width, y - 0.5 * params_.height, viewFocal_);
        return (viewRotation_ * ray).normalized();
    }
    const double phi = longitudeAt(x);
    const double theta = latitudeAt(y);
    return Eigen::Vector3d(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi),
                           std::sin(theta));
}

std::optional<Eigen::Vector2d> PanoramaGrid::pixelOf(const Eigen::Vector3d& direction) const
{
    double x = 0, y = 0;
    if (params_.type == GridType::rectilinear) {
        const Eigen::Vector3d ray = viewRotation_.transpose() * direction;
        if (ray.z() <= 0)
            return std::nullopt;
        x = viewFocal_ * ray.x() / ray.z() + 0.5 * params_.width;
        y = viewFocal_ * ray.y() / ray.z() + 0.5 * params_.height;
    } else {
        double phi = std::atan2(direction.y(), direction.x());
        if (phi > params_.lonMax)
            phi -= 2 * kPi;
        if (phi < params_.lonMin && phi + 2 * kPi <= params_.lonMax)
            phi += 2 * kPi;
        const double theta = std::atan2(direction.z(), std::hypot(direction.x(), direction.y()));
        x = (params_.lonMax - phi) / (params_.lonMax - params_.lonMin) * params_.width;
        const double top = latitudeCoordinate(params_.type, params_.latMax);
        const double bottom = latitudeCoordinate(params_.type, params_.latMin);
        y = (top - latitudeCoordinate(params_.type, theta)) / (top - bottom) * params_.height;
    }
    if (x < 0 || y < 0 || x >= params_.width || y >= params_.height)
        return std::nullopt;
    return Eigen::Vector2d(x, y);
}

Result<PanoramaGrid> PanoramaGrid::refined(double x0, double y0, double x1, double y1, int width,
                                           int height) const
{
    if (params_.type == GridType::rectilinear)
        return fail(Errc::unsupported, "grid: rectilinear views are refined by their hfov, not by a region");
    if (!(x0 >= 0 && y0 >= 0 && x1 <= params_.width && y1 <= params_.height && x0 < x1 && y0 < y1))
        return fail(Errc::invalid_argument, "grid: refinement region is empty or off the grid");
    GridParams p = params_;
    p.width = width;
    p.height = height;
    p.lonMax = longitudeAt(x0);
    p.lonMin = longitudeAt(x1);
    p.latMax = latitudeAt(y0);
    p.latMin = latitudeAt(y1);
    return create(p);
}

} // namespace camhead::lut
