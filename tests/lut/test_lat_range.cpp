// --lat-range auto: the latitude band the rig's cameras see (lut::coveredLatitudes), on the shipped rigs.
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

using namespace camhead;
using namespace camhead::lut;

namespace {

constexpr double kPi = std::numbers::pi;
const std::filesystem::path rigs = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

calib::Rig loadShipped(const std::string& name)
{
    auto rig = calib::loadRig(rigs / (name + ".json"), calib::RigFormat::camhead);
    REQUIRE(rig);
    return *rig;
}

Lut buildFeather(const calib::Rig& rig, const GridParams& params)
{
    auto grid = PanoramaGrid::create(params);
    REQUIRE(grid);
    BuildOptions options;
    options.blend = BlendMode::feather;
    options.threads = 2;
    auto built = buildLut(rig, *grid, options);
    REQUIRE(built);
    return std::move(built->lut);
}

bool covered(const Lut& lut, int u, int v) { return !lut.at(u, v, 0).empty(); }

// Straight from the camera models: does some camera image this direction?
bool imaged(const calib::Rig& rig, const Eigen::Vector3d& direction)
{
    for (const auto& camera : rig.cameras)
        if (camera.inFieldOfView(direction))
            if (const auto pixel = camera.project(direction); pixel && camera.inSensor(*pixel))
                return true;
    return false;
}

Eigen::Vector3d atLatitude(double latitude, double longitude)
{
    return {std::cos(latitude) * std::cos(longitude), std::cos(latitude) * std::sin(longitude), std::sin(latitude)};
}

} // namespace

TEST_CASE("the auto latitude band is tight: nothing is imaged just outside it, something just inside", "[lut]")
{
    for (const std::string name : {"ring8-imx219", "hemisphere49-vga"}) {
        INFO(name);
        const auto rig = loadShipped(name);
        const auto band = coveredLatitudes(rig);
        REQUIRE(band);
        CHECK(band->min < band->max);
        constexpr double kProbe = 0.1 * kPi / 180; // 0.1 degree
        constexpr int kLongitudes = 7200;          // every 0.05 degrees
        auto anyImaged = [&](double latitude) {
            for (int i = 0; i < kLongitudes; ++i)
                if (imaged(rig, atLatitude(latitude, 2 * kPi * i / kLongitudes - kPi)))
                    return true;
            return false;
        };
        for (const double edge : {band->min, band->max}) {
            const double outward = edge == band->min ? -1 : 1;
            if (std::abs(edge) < kPi / 2 - kProbe) // a pole the rig sees has nothing beyond it
                CHECK_FALSE(anyImaged(edge + outward * kProbe));
            CHECK(anyImaged(edge - outward * kProbe));
        }
    }
}

TEST_CASE("a panorama over the auto band has no all-black row and keeps every pixel the full sphere covers", "[lut]")
{
    for (const std::string name : {"ring8-imx219", "hemisphere49-vga"}) {
        const auto rig = loadShipped(name);
        const auto seen = coveredLatitudes(rig);
        REQUIRE(seen);
        for (const auto type : {GridType::equirect, GridType::cpd, GridType::cylinder}) {
            if (type == GridType::cylinder && seen->max >= kPi / 2 - 1e-6) {
                // The hemisphere sees the zenith: no cylinder reaches it, and auto says so.
                CHECK_FALSE(autoLatitudes(rig, PanoramaGrid::defaults(type, 256, 128)));
                continue;
            }
            // 2048x1024 (the daemon's size): a cylinder's rows there are finer than a
            // sensor corner's tip, so its edges are pulled in by autoLatitudes.
            std::vector<std::pair<int, int>> sizes{{256, 128}, {128, 64}, {512, 96}};
            if (name == "ring8-imx219")
                sizes.emplace_back(2048, 1024);
            for (const auto& [width, height] : sizes) {
                INFO(name << " " << gridTypeName(type) << " " << width << "x" << height);
                auto params = PanoramaGrid::defaults(type, width, height);
                const auto band = autoLatitudes(rig, params);
                REQUIRE(band);
                CHECK(band->min >= seen->min); // inside what the cameras see
                CHECK(band->max <= seen->max);
                auto full = params;
                if (type == GridType::cylinder) { // the widest band a cylinder grid can take
                    full.latMin = -kPi / 2 + 1e-3;
                    full.latMax = kPi / 2 - 1e-3;
                }
                params.latMin = band->min;
                params.latMax = band->max;
                const Lut fullLut = buildFeather(rig, full);
                const Lut bandLut = buildFeather(rig, params);
                int blackRowsFull = 0;
                for (int v = 0; v < height; ++v) {
                    bool any = false, anyFull = false;
                    for (int u = 0; u < width; ++u) {
                        any = any || covered(bandLut, u, v);
                        anyFull = anyFull || covered(fullLut, u, v);
                    }
                    CHECK(any);
                    blackRowsFull += anyFull ? 0 : 1;
                }
                CHECK(blackRowsFull > 0); // the band is narrower than the sphere: it removed rows
                // Every direction the full-sphere panorama covers lies inside the band.
                auto fullGrid = PanoramaGrid::create(full);
                REQUIRE(fullGrid);
                double highest = -kPi, lowest = kPi;
                for (int v = 0; v < height; ++v)
                    for (int u = 0; u < width; ++u)
                        if (covered(fullLut, u, v)) {
                            highest = std::max(highest, fullGrid->latitudeAt(v + 0.5));
                            lowest = std::min(lowest, fullGrid->latitudeAt(v + 0.5));
                        }
                CHECK(lowest >= band->min);
                CHECK(highest <= band->max);
            }
        }
    }
}

TEST_CASE("the auto band follows the rig: a camera pitched up raises its top", "[lut]")
{
    auto rig = loadShipped("ring8-imx219");
    const auto level = coveredLatitudes(rig);
    REQUIRE(level);
    auto& camera = rig.cameras[3];
    const Eigen::Vector3d axis = camera.opticalAxis();
    camera.rotation = calib::Camera::rotationFromYawPitchRoll(std::atan2(axis.y(), axis.x()), 10 * kPi / 180, 0);
    REQUIRE(camera.opticalAxis().z() == Approx(std::sin(10 * kPi / 180)));
    const auto pitched = coveredLatitudes(rig);
    REQUIRE(pitched);
    CHECK(pitched->max > level->max + 5 * kPi / 180);
    // The ring's other cameras still reach as low: the same bottom.
    CHECK(pitched->min == Approx(level->min).margin(1e-9));
}
