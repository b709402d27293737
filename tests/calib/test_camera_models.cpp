// Camera models: where a direction lands on the sensor, and back.
#include "camhead/calib/camera.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace camhead::calib;

namespace {

constexpr double kPi = std::numbers::pi;

Camera makeCamera(LensModel model)
{
    Camera c;
    c.id = "test";
    c.model = model;
    c.width = 1640;
    c.height = 1232;
    c.fx = model == LensModel::pinhole ? 1100 : 600;
    c.fy = c.fx * 1.01;
    c.cx = 821.3;
    c.cy = 611.7;
    if (model == LensModel::pinhole)
        c.distortion = {-0.05, 0.01, 0.001, -0.0015, 0.0005};
    else if (model == LensModel::fisheye)
        c.distortion = {0.02, -0.005, 0.001, -0.0002, 0};
    else
        c.distortion = {0.01, -0.001, 0, 0, 0};
    c.rotation = Camera::rotationFromYawPitchRoll(0, 0, 0);
    c.fovRadians = c.sensorFieldOfView();
    return c;
}

double roundTripError(const Camera& camera, const Eigen::Vector2d& pixel)
{
    const auto back = camera.project(camera.unproject(pixel));
    REQUIRE(back);
    return (*back - pixel).norm();
}

} // namespace

TEST_CASE("a camera looking along +x sees +x at its principal point", "[calib]")
{
    for (auto model : {LensModel::pinhole, LensModel::fisheye, LensModel::ftheta}) {
        const Camera camera = makeCamera(model);
        const auto pixel = camera.project(Eigen::Vector3d::UnitX());
        REQUIRE(pixel);
        CHECK(pixel->x() == Approx(camera.cx).margin(1e-9));
        CHECK(pixel->y() == Approx(camera.cy).margin(1e-9));
    }
}

TEST_CASE("the level camera's image right is world -y and image down is world -z", "[calib]")
{
    const Camera camera = makeCamera(LensModel::pinhole);
    const auto right = camera.project(Eigen::Vector3d(1, -0.1, 0).normalized());
    const auto down = camera.project(Eigen::Vector3d(1, 0, -0.1).normalized());
    REQUIRE(right);
    REQUIRE(down);
    CHECK(right->x() > camera.cx);
    CHECK(down->y() > camera.cy);
}

TEST_CASE("yaw turns the optical axis towards +y and pitch towards +z", "[calib]")
{
    const Eigen::Vector3d yawed = Camera::rotationFromYawPitchRoll(kPi / 2, 0, 0).col(2);
    const Eigen::Vector3d pitched = Camera::rotationFromYawPitchRoll(0, kPi / 2, 0).col(2);
    CHECK((yawed - Eigen::Vector3d::UnitY()).norm() < 1e-12);
    CHECK((pitched - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
}

TEST_CASE("project and unproject round-trip below 1e-6 px for every lens model", "[calib]")
{
    for (auto model : {LensModel::pinhole, LensModel::fisheye, LensModel::ftheta}) {
        INFO(lensModelName(model));
        const Camera camera = makeCamera(model);
        double worst = 0;
        for (int y = 0; y < camera.height; y += 77)
            for (int x = 0; x < camera.width; x += 91)
                worst = std::max(worst, roundTripError(camera, Eigen::Vector2d(x + 0.37, y + 0.61)));
        worst = std::max(worst, roundTripError(camera, Eigen::Vector2d(0, 0)));
        worst = std::max(worst, roundTripError(camera, Eigen::Vector2d(1639, 1231)));
        CHECK(worst < 1e-6);
    }
}

TEST_CASE("a pinhole camera does not image directions behind it", "[calib]")
{
    const Camera camera = makeCamera(LensModel::pinhole);
    CHECK_FALSE(camera.project(-Eigen::Vector3d::UnitX()));
    CHECK_FALSE(camera.project(Eigen::Vector3d::UnitY()));
}

TEST_CASE("a fisheye camera images directions beyond 90 degrees", "[calib]")
{
    const Camera camera = makeCamera(LensModel::fisheye);
    const auto side = camera.project(Eigen::Vector3d(-0.1, -1, 0).normalized());
    REQUIRE(side);
    CHECK(side->x() > camera.cx + camera.fx * kPi / 2);
}

TEST_CASE("a distortion polynomial is not used past the point where it folds back", "[calib]")
{
    Camera camera = makeCamera(LensModel::pinhole);
    camera.distortion = {-0.5, 0, 0, 0, 0}; // r (1 - 0.5 r^2) turns at r = 0.816
    CHECK(camera.project(Eigen::Vector3d(1, -0.7, 0).normalized()));
    CHECK_FALSE(camera.project(Eigen::Vector3d(1, -0.9, 0).normalized()));
}

TEST_CASE("the vignetting gain is one at the principal point and undoes the falloff at the corner", "[calib]")
{
    Camera camera = makeCamera(LensModel::pinhole);
    camera.cx = 819.5;
    camera.cy = 615.5;
    camera.vignetting = {-0.3, 0.05, 0};
    CHECK(camera.vignettingGain(Eigen::Vector2d(819.5, 615.5)) == Approx(1.0));
    // rho = 1 at a corner of the half-diagonal: V = 1 - 0.3 + 0.05.
    CHECK(camera.vignettingGain(Eigen::Vector2d(-0.5, -0.5)) == Approx(1 / 0.75));
}

TEST_CASE("the field-of-view cone limits what a camera selects", "[calib]")
{
    Camera camera = makeCamera(LensModel::fisheye);
    camera.fovRadians = kPi / 2;
    CHECK(camera.inFieldOfView(Eigen::Vector3d(1, 0.9, 0).normalized()));
    CHECK_FALSE(camera.inFieldOfView(Eigen::Vector3d(1, 1.1, 0).normalized()));
}
