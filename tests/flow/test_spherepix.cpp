// Flow on the sphere for a rotating virtual rig: Spherepix-style patches vs the equirectangular image.
#include "camhead/flow/spherepix.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace camhead;
using namespace camhead::flow;

namespace {

constexpr int EW = 256, EH = 128;

// A band-limited texture on the sphere: sinusoids of the 3D direction with
// angular periods of about 15 to 40 degrees.
class SphereTexture {
public:
    SphereTexture()
    {
        std::mt19937 rng(21);
        std::normal_distribution<double> n(0, 1);
        std::uniform_real_distribution<double> k(9, 24), phase(0, 2 * M_PI);
        for (int i = 0; i < 30; ++i) {
            Vec3 a{n(rng), n(rng), n(rng)};
            const double s = k(rng) / std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
            waves_.push_back({{a.x * s, a.y * s, a.z * s}, phase(rng)});
        }
    }
    double operator()(const Vec3& d) const
    {
        double s = 0;
        for (const auto& [k, p] : waves_)
            s += std::sin(k.x * d.x + k.y * d.y + k.z * d.z + p);
        return 127.5 + 105.0 * s / std::sqrt(double(waves_.size()) / 2.0);
    }

private:
    std::vector<std::pair<Vec3, double>> waves_;
};

// The rig turns about the y axis (horizontal: the scene crosses both poles)
// by `angle` per frame; frame k sees the scene rotated by -k * angle.
Vec3 rotateY(const Vec3& d, double a)
{
    return {std::cos(a) * d.x + std::sin(a) * d.z, d.y, -std::sin(a) * d.x + std::cos(a) * d.z};
}

std::vector<std::uint8_t> render(const SphereTexture& tex, double angle)
{
    std::vector<std::uint8_t> img(std::size_t(EW) * EH);
    for (int y = 0; y < EH; ++y)
        for (int x = 0; x < EW; ++x) {
            const Vec3 d = equirectDirection(x + 0.5, y + 0.5, EW, EH);
            img[std::size_t(y) * EW + x] = static_cast<std::uint8_t>(std::lround(tex(rotateY(d, angle))));
        }
    return img;
}

double angleBetween(const Vec3& a, const Vec3& b)
{
    const double c = a.x * b.x + a.y * b.y + a.z * b.z;
    return std::acos(std::clamp(c, -1.0, 1.0));
}

} // namespace

TEST_CASE("Patches on the sphere measure a rotation near the poles better than the equirectangular image", "[flow][sphere]")
{
    const double step = 0.6 * M_PI / 180.0; // 0.43 px/frame at the equator of both grids
    const SphereTexture tex;
    auto equirect = FlowFilter::create(EW, EH, Params::forMaxflow(4, 3));
    auto patches = SpherePatches::create(72, 100.0, Params::forMaxflow(2, 2));
    REQUIRE(equirect);
    REQUIRE(patches);
    for (int k = 0; k <= 25; ++k) {
        const auto frame = render(tex, step * k);
        REQUIRE(equirect->push(frame, EW));
        REQUIRE(patches->push(frame, EW, EH));
    }
    // Ground truth: frame k shows tex(R(k step) d), so the point seen at d now
    // showed at R(step) d one frame ago.
    const FlowField eqFlow = equirect->flow();
    double eqPolar = 0, pxPolar = 0, eqAll = 0, pxAll = 0;
    long nPolar = 0, nAll = 0;
    for (int y = 0; y < EH; y += 2)
        for (int x = 0; x < EW; x += 2) {
            const Vec3 d = equirectDirection(x + 0.5, y + 0.5, EW, EH);
            const Vec3 was = rotateY(d, step);
            const double eq = angleBetween(equirectPreviousDirection(eqFlow, d), was);
            const double px = angleBetween(patches->previousDirection(d), was);
            eqAll += eq;
            pxAll += px;
            ++nAll;
            if (std::abs(d.z) > std::sin(60 * M_PI / 180)) {
                eqPolar += eq;
                pxPolar += px;
                ++nPolar;
            }
        }
    const double deg = 180 / M_PI;
    eqPolar *= deg / double(nPolar);
    pxPolar *= deg / double(nPolar);
    eqAll *= deg / double(nAll);
    pxAll *= deg / double(nAll);
    INFO("mean angular error, deg (rotation " << step * deg << " deg/frame): above 60 deg latitude equirect "
                                              << eqPolar << ", patches " << pxPolar << "; whole sphere equirect "
                                              << eqAll << ", patches " << pxAll);
    CHECK(pxPolar < 0.5 * eqPolar);
    CHECK(pxAll < eqAll);
    CHECK(pxAll < 0.25 * step * deg);
}

TEST_CASE("Patches refuse a field of view that leaves gaps", "[flow][sphere]")
{
    auto p = SpherePatches::create(32, 80.0, Params::forMaxflow(2, 1));
    REQUIRE_FALSE(p);
    CHECK(p.error().message().find("80.0") != std::string::npos);
}
