// Spherepix-style cube patches with one flow filter each, and equirectangular flow on the sphere.
#include "camhead/flow/spherepix.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace camhead::flow {

namespace {

constexpr double pi = std::numbers::pi;

Vec3 normalised(Vec3 v)
{
    const double n = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return {v.x / n, v.y / n, v.z / n};
}

double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

float sampleBilinear(const Plane<float>& p, double x, double y)
{
    const double cx = std::clamp(x, 0.0, double(p.width - 1)), cy = std::clamp(y, 0.0, double(p.height - 1));
    const int x0 = std::min(int(cx), p.width - 2), y0 = std::min(int(cy), p.height - 2);
    const float fx = float(cx - x0), fy = float(cy - y0);
    return (p.at(x0, y0) * (1 - fx) + p.at(x0 + 1, y0) * fx) * (1 - fy) +
           (p.at(x0, y0 + 1) * (1 - fx) + p.at(x0 + 1, y0 + 1) * fx) * fy;
}

} // namespace

Vec3 equirectDirection(double x, double y, int width, int height)
{
    const double lon = x / width * 2 * pi - pi, lat = pi / 2 - y / height * pi;
    return {std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat)};
}

void equirectPixel(const Vec3& d, int width, int height, double& x, double& y)
{
    const double lon = std::atan2(d.y, d.x), lat = std::asin(std::clamp(d.z, -1.0, 1.0));
    x = (lon + pi) / (2 * pi) * width;
    y = (pi / 2 - lat) / pi * height;
}

Vec3 equirectPreviousDirection(const FlowField& flow, const Vec3& d)
{
    const int w = flow.u.width, h = flow.u.height;
    double x, y;
    equirectPixel(d, w, h, x, y);
    const float u = sampleBilinear(flow.u, x - 0.5, y - 0.5), v = sampleBilinear(flow.v, x - 0.5, y - 0.5);
    double px = x - u, py = y - v;
    if (py < 0) { // across the pole: the other side of the sphere
        py = -py;
        px += w / 2.0;
    } else if (py > h) {
        py = 2.0 * h - py;
        px += w / 2.0;
    }
    px = std::fmod(std::fmod(px, double(w)) + w, double(w));
    return equirectDirection(px, py, w, h);
}

Result<SpherePatches> SpherePatches::create(int size, double fovDegrees, const Params& params)
{
    if (!(fovDegrees > 90.0 && fovDegrees < 150.0))
        return fail(Errc::invalid_argument, "spherepix: patch field of view " + std::to_string(fovDegrees) +
                                                " deg must be within (90, 150) so the six patches overlap");
    SpherePatches s(size, std::tan(fovDegrees * pi / 360.0));
    const std::array<std::array<Vec3, 3>, 6> frames{{
        {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
        {{{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}}},
        {{{-1, 0, 0}, {0, -1, 0}, {0, 0, 1}}},
        {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}},
        {{{0, 0, 1}, {0, 1, 0}, {-1, 0, 0}}},
        {{{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}},
    }};
    for (std::size_t i = 0; i < 6; ++i) {
        Patch& p = s.patches_[i];
        p.forward = frames[i][0];
        p.right = frames[i][1];
        p.up = frames[i][2];
        auto f = FlowFilter::create(size, size, params);
        if (!f)
            return fail(Error(f.error()).context("spherepix: patch " + std::to_string(i) + ": "));
        p.filter.emplace(std::move(*f));
    }
    return s;
}

Vec3 SpherePatches::patchDirection(const Patch& p, double x, double y) const
{
    // pixel centres span [-tanHalf, tanHalf] on the tangent plane; y grows down
    const double a = ((x + 0.5) / size_ * 2 - 1) * tanHalf_, b = (1 - (y + 0.5) / size_ * 2) * tanHalf_;
    return normalised({p.forward.x + a * p.right.x + b * p.up.x, p.forward.y + a * p.right.y + b * p.up.y,
                       p.forward.z + a * p.right.z + b * p.up.z});
}

std::size_t SpherePatches::faceOf(const Vec3& d) const
{
    std::size_t best = 0;
    for (std::size_t i = 1; i < 6; ++i)
        if (dot(d, patches_[i].forward) > dot(d, patches_[best].forward))
            best = i;
    return best;
}

Status SpherePatches::push(std::span<const std::uint8_t> equirect, int width, int height)
{
    if (width < 4 || height < 2 || equirect.size() < std::size_t(width) * height)
        return fail(Errc::invalid_argument, "spherepix: equirectangular frame of " + std::to_string(equirect.size()) +
                                                " bytes cannot hold " + std::to_string(width) + "x" +
                                                std::to_string(height) + " grey pixels");
    scratch_.resize(std::size_t(size_) * size_);
    for (Patch& p : patches_) {
        for (int y = 0; y < size_; ++y)
            for (int x = 0; x < size_; ++x) {
                double ex, ey;
                equirectPixel(patchDirection(p, x, y), width, height, ex, ey);
                // bilinear, longitude wrapping, latitude clamped
                const double sx = ex - 0.5, sy = std::clamp(ey - 0.5, 0.0, height - 1.0);
                const int x0 = int(std::floor(sx)), y0 = std::min(int(sy), height - 2);
                const double fx = sx - x0, fy = sy - y0;
                auto at = [&](int xx, int yy) {
                    return double(equirect[std::size_t(yy) * width + std::size_t(((xx % width) + width) % width)]);
                };
                const double v = (at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
                                 (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy;
                scratch_[std::size_t(y) * size_ + x] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
            }
        if (auto s = p.filter->push(scratch_, std::size_t(size_)); !s)
            return s;
    }
    return ok();
}

Vec3 SpherePatches::previousDirection(const Vec3& d) const
{
    const Patch& p = patches_[faceOf(d)];
    // d on the patch's tangent plane, in pixels
    const double f = dot(d, p.forward);
    const double a = dot(d, p.right) / f, b = dot(d, p.up) / f;
    const double x = (a / tanHalf_ + 1) / 2 * size_ - 0.5, y = (1 - b / tanHalf_) / 2 * size_ - 0.5;
    const auto& u = p.filter->flowU();
    const auto& v = p.filter->flowV();
    return patchDirection(p, x - sampleBilinear(u, x, y), y - sampleBilinear(v, x, y));
}

} // namespace camhead::flow
