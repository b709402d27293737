// Rig validation: every bad parameter is refused with the camera and the field named.
#include "camhead/calib/rig.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace camhead;
using namespace camhead::calib;

namespace {

Rig goodRig()
{
    Camera c;
    c.id = "cam0";
    c.width = 640;
    c.height = 480;
    c.fx = c.fy = 500;
    c.cx = 319.5;
    c.cy = 239.5;
    c.rotation = Camera::rotationFromYawPitchRoll(0, 0, 0);
    c.fovRadians = 1.2;
    Rig rig;
    rig.name = "test";
    rig.cameras = {c, c};
    rig.cameras[1].id = "cam1";
    return rig;
}

std::string errorOf(const Rig& rig)
{
    auto status = rig.validate();
    REQUIRE_FALSE(status);
    CHECK(status.error().code() == Errc::invalid_argument);
    return status.error().message();
}

} // namespace

TEST_CASE("a well-formed rig validates", "[calib]") { CHECK(goodRig().validate()); }

TEST_CASE("a rotation that is not orthonormal is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[1].rotation(0, 0) += 0.01;
    CHECK(errorOf(rig).find("camera \"cam1\" (cameras[1]): rotation: not orthonormal") == 0);
}

TEST_CASE("a rotation within the tolerance is accepted", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[1].rotation(0, 1) += 1e-8;
    CHECK(rig.validate());
}

TEST_CASE("a reflection is refused as a rotation", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[0].rotation.col(0) *= -1;
    CHECK(errorOf(rig).find("camera \"cam0\" (cameras[0]): rotation: is a reflection") == 0);
}

TEST_CASE("a non-positive focal length is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[0].fy = 0;
    CHECK(errorOf(rig).find("camera \"cam0\" (cameras[0]): fy: 0") == 0);
}

TEST_CASE("a zero image size is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[1].width = 0;
    CHECK(errorOf(rig).find("camera \"cam1\" (cameras[1]): resolution: 0x480") == 0);
}

TEST_CASE("a number that is not finite is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[0].distortion[2] = std::numeric_limits<double>::quiet_NaN();
    CHECK(errorOf(rig).find("camera \"cam0\" (cameras[0]): distortion[2]: not a finite number") == 0);
    rig = goodRig();
    rig.cameras[0].position.x() = std::numeric_limits<double>::infinity();
    CHECK(errorOf(rig).find("position: not finite") != std::string::npos);
}

TEST_CASE("a principal point off the sensor is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[0].cx = 700;
    CHECK(errorOf(rig).find("camera \"cam0\" (cameras[0]): cx: ") == 0);
}

TEST_CASE("a pinhole field of view of 180 degrees or more is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[0].fovRadians = 3.2;
    CHECK(errorOf(rig).find("fov: 183.3") != std::string::npos);
    rig.cameras[0].model = LensModel::fisheye;
    CHECK(rig.validate());
}

TEST_CASE("two cameras with one id are refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras[1].id = "cam0";
    CHECK(errorOf(rig) == "camera \"cam0\" (cameras[1]): id: used by an earlier camera");
}

TEST_CASE("a rig without cameras is refused", "[calib]")
{
    Rig rig = goodRig();
    rig.cameras.clear();
    CHECK(errorOf(rig) == "rig \"test\": no cameras");
}

TEST_CASE("the calibration hash changes with any parameter", "[calib]")
{
    const Rig a = goodRig();
    Rig b = goodRig();
    CHECK(a.calibrationHash() == b.calibrationHash());
    b.cameras[1].distortion[0] = 1e-12;
    CHECK(a.calibrationHash() != b.calibrationHash());
}
