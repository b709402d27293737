// Rig importers: camhead, OpenCV, Kalibr and Surround 360 files become the same rig model.
#include "camhead/calib/rig_import.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <limits>
#include <numbers>
#include <set>

using namespace camhead;
using namespace camhead::calib;
using nlohmann::json;

namespace {

const std::filesystem::path sourceDir(CAMHEAD_SOURCE_DIR);
const std::filesystem::path fixtures = sourceDir / "tests" / "calib" / "fixtures";
const std::filesystem::path rigs = sourceDir / "bsp" / "rigs";

json ring8()
{
    std::ifstream in(rigs / "ring8-imx219.json");
    return json::parse(in);
}

std::string camheadError(const json& doc)
{
    auto rig = parseCamheadRig(doc.dump(), "variant.json");
    REQUIRE_FALSE(rig);
    return rig.error().message();
}

bool near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tolerance = 1e-9)
{
    return (a - b).norm() < tolerance;
}

} // namespace

TEST_CASE("the ring8 rig loads eight fisheye cameras 45 degrees apart", "[calib][import]")
{
    auto rig = loadRig(rigs / "ring8-imx219.json", RigFormat::camhead);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 8);
    CHECK(rig->cameras[0].model == LensModel::fisheye);
    CHECK(near(rig->cameras[2].opticalAxis(), Eigen::Vector3d::UnitY()));
    CHECK(rig->cameras[5].fovRadians == Approx(160 * std::numbers::pi / 180));
}

TEST_CASE("the hemisphere rig loads 49 cameras on 5 latitude rings", "[calib][import]")
{
    auto rig = loadRig(rigs / "hemisphere49-vga.json", RigFormat::camhead);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 49);
    std::set<long> latitudes;
    for (const auto& camera : rig->cameras)
        latitudes.insert(std::lround(std::asin(camera.opticalAxis().z()) * 180 / std::numbers::pi * 10));
    CHECK(latitudes.size() == 5);
    CHECK(near(rig->cameras.back().opticalAxis(), Eigen::Vector3d::UnitZ()));
}

TEST_CASE("a camhead rig written and read back keeps its calibration", "[calib][import]")
{
    auto rig = loadRig(rigs / "hemisphere49-vga.json", RigFormat::camhead);
    REQUIRE(rig);
    auto again = parseCamheadRig(formatCamheadRig(*rig), "again.json");
    REQUIRE(again);
    REQUIRE(again->cameras.size() == rig->cameras.size());
    CHECK((again->cameras[7].rotation - rig->cameras[7].rotation).norm() == 0);
    CHECK(again->cameras[7].fovRadians == Approx(rig->cameras[7].fovRadians).epsilon(1e-14));
}

TEST_CASE("a camhead rig names the JSON path of a missing field", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][3].erase("fx");
    CHECK(camheadError(doc) == "variant.json: $.cameras[3].fx: missing");
}

TEST_CASE("a camhead rig refuses an unknown key", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][1]["fov_degs"] = 100;
    CHECK(camheadError(doc) == "variant.json: $.cameras[1].fov_degs: unknown key");
}

TEST_CASE("a camhead rig refuses an unknown lens model", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][0]["model"] = "orthographic";
    CHECK(camheadError(doc).find("variant.json: $.cameras[0].model: unknown lens model \"orthographic\"") == 0);
}

TEST_CASE("a camhead rig refuses too many distortion coefficients for its model", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][2]["distortion"] = {0, 0, 0, 0, 0};
    CHECK(camheadError(doc) == "variant.json: $.cameras[2].distortion: expected 0 to 4 numbers, got 5");
}

TEST_CASE("a camhead rig needs exactly one rotation", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][4]["rotation_matrix"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    CHECK(camheadError(doc) ==
          "variant.json: $.cameras[4]: needs exactly one of rotation_ypr_deg and rotation_matrix");
}

TEST_CASE("a camhead rig reports a validation failure with the file and camera", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][6]["fy"] = -700;
    CHECK(camheadError(doc).find("variant.json: camera \"cam6\" (cameras[6]): fy: ") == 0);
}

TEST_CASE("a camhead rig of another schema is refused", "[calib][import]")
{
    json doc = ring8();
    doc["schema"] = "camhead-rig/9";
    CHECK(camheadError(doc) == "variant.json: $.schema: \"camhead-rig/9\" is not camhead-rig/1");
}

TEST_CASE("text that is not JSON is refused", "[calib][import]")
{
    auto rig = parseCamheadRig("{\"cameras\": [", "broken.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("broken.json: not valid JSON") == 0);
}

TEST_CASE("a missing rig file is reported as not found", "[calib][import]")
{
    auto rig = loadRig(fixtures / "nowhere.json", RigFormat::camhead);
    REQUIRE_FALSE(rig);
    CHECK(rig.error().code() == Errc::not_found);
}

TEST_CASE("an OpenCV YAML calibration gives its intrinsics and distortion", "[calib][import]")
{
    auto rig = loadRig(fixtures / "opencv_cam0.yml", RigFormat::opencv);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 1);
    const auto& c = rig->cameras[0];
    CHECK(c.id == "opencv_cam0");
    CHECK(c.fx == 1100.5);
    CHECK(c.cy == 616.75);
    CHECK(c.distortion[3] == -0.002);
    CHECK(c.width == 1640);
    CHECK(near(c.opticalAxis(), Eigen::Vector3d::UnitX()));
}

TEST_CASE("an OpenCV list of files gives one camera each, with R and T as extrinsics", "[calib][import]")
{
    auto rig = loadRig(fixtures / "opencv_list.yml", RigFormat::opencv);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 2);
    const auto& c = rig->cameras[1];
    CHECK(c.id == "opencv_cam1");
    CHECK(near(c.opticalAxis(), -Eigen::Vector3d::UnitY()));
    CHECK(near(c.position, Eigen::Vector3d(0, -0.05, 0)));
}

TEST_CASE("an OpenCV JSON fisheye calibration reads as an equidistant fisheye", "[calib][import]")
{
    auto rig = loadRig(fixtures / "opencv_fisheye.json", RigFormat::opencv);
    REQUIRE(rig);
    const auto& c = rig->cameras.at(0);
    CHECK(c.id == "fish0");
    CHECK(c.model == LensModel::fisheye);
    CHECK(c.distortion[2] == 0.0005);
    CHECK(c.fovRadians == Approx(200 * std::numbers::pi / 180));
}

TEST_CASE("an OpenCV calibration without camera_matrix names the missing key", "[calib][import]")
{
    auto rig = parseOpencvCalibration("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n", "x.yml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "x.yml: $.camera_matrix: missing");
}

TEST_CASE("an OpenCV calibration with unmodelled rational coefficients is refused", "[calib][import]")
{
    const std::string text = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                             "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                             "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
                             "distortion_coefficients: !!opencv-matrix\n  rows: 1\n  cols: 8\n  dt: d\n"
                             "  data: [0.1, 0, 0, 0, 0, 0.2, 0, 0]\n";
    auto rig = parseOpencvCalibration(text, "x.yml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("x.yml: $.distortion_coefficients: coefficient 5 is not zero") == 0);
}

TEST_CASE("a Kalibr camchain chains T_cn_cnm1 from cam0, which looks along +x", "[calib][import]")
{
    auto rig = loadRig(fixtures / "kalibr_camchain.yaml", RigFormat::kalibr);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 2);
    CHECK(rig->cameras[0].id == "cam0");
    CHECK(rig->cameras[0].fx == 461.6);
    CHECK(rig->cameras[0].distortion[2] == 0.00019);
    CHECK(near(rig->cameras[0].opticalAxis(), Eigen::Vector3d::UnitX()));
    const auto& c1 = rig->cameras[1];
    CHECK(c1.model == LensModel::fisheye);
    CHECK(near(c1.opticalAxis(), -Eigen::Vector3d::UnitY()));
    CHECK(near(c1.position, Eigen::Vector3d(0, -0.1, 0)));
}

TEST_CASE("a Kalibr camchain with an unsupported distortion model names it", "[calib][import]")
{
    auto rig = parseKalibrCamchain("cam0:\n  camera_model: pinhole\n  intrinsics: [1, 1, 1, 1]\n"
                                   "  distortion_model: fov\n  distortion_coeffs: [0.9]\n"
                                   "  resolution: [2, 2]\n",
                                   "chain.yaml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() ==
          "chain.yaml: $.cam0.distortion_model: \"fov\" is not supported (known: radtan, equidistant)");
}

TEST_CASE("a Kalibr camera without its chained transform is refused", "[calib][import]")
{
    auto rig = parseKalibrCamchain(
        "cam0:\n  camera_model: pinhole\n  intrinsics: [400, 400, 320, 240]\n"
        "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n"
        "cam1:\n  camera_model: pinhole\n  intrinsics: [400, 400, 320, 240]\n"
        "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n",
        "chain.yaml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "chain.yaml: $.cam1.T_cn_cnm1: missing");
}

TEST_CASE("a Surround 360 rig maps forward/up/right and the focal signs onto the camera", "[calib][import]")
{
    auto rig = loadRig(fixtures / "surround360_rig.json", RigFormat::surround360);
    REQUIRE(rig);
    REQUIRE(rig->cameras.size() == 2);
    const auto& side = rig->cameras[0];
    CHECK(side.model == LensModel::pinhole);
    CHECK(near(side.position, Eigen::Vector3d(0.1, 0, 0)));
    CHECK(side.fy == 1240);
    // A point above the axis lands above the principal point (smaller y).
    const auto above = side.project(Eigen::Vector3d(1, 0, 0.1).normalized());
    REQUIRE(above);
    CHECK(above->y() < side.cy);
    const auto& top = rig->cameras[1];
    CHECK(top.model == LensModel::ftheta);
    CHECK(top.fovRadians == Approx(2 * 1.9)); // Surround 360's fov is from the axis
    CHECK(near(top.opticalAxis(), Eigen::Vector3d::UnitZ()));
}

TEST_CASE("a Surround 360 FTHETA camera covers the directions up to fov off its axis", "[calib][import]")
{
    auto rig = loadRig(fixtures / "surround360_rig.json", RigFormat::surround360);
    REQUIRE(rig);
    const auto& top = rig->cameras[1]; // fov 1.9 rad, f 620 px on 2048x2048: circle radius 1178 px
    const Eigen::Vector3d diagonal = (top.rotation.col(0) + top.rotation.col(1)).normalized();
    auto offAxis = [&](double angle) {
        return Eigen::Vector3d(std::cos(angle) * top.opticalAxis() + std::sin(angle) * diagonal);
    };
    for (double angle : {0.5, 1.2, 1.85}) {
        CAPTURE(angle);
        CHECK(top.inFieldOfView(offAxis(angle)));
        const auto pixel = top.project(offAxis(angle));
        REQUIRE(pixel);
        CHECK(top.inSensor(*pixel));
    }
    // Past fov the direction is still on the sensor (the corners reach 2.34 rad) but not seen.
    const auto beyond = top.project(offAxis(1.95));
    REQUIRE(beyond);
    CHECK(top.inSensor(*beyond));
    CHECK_FALSE(top.inFieldOfView(offAxis(1.95)));
}

TEST_CASE("a Surround 360 fov wider than the sensor images is the sensor's", "[calib][import]")
{
    std::ifstream in(fixtures / "surround360_rig.json");
    json doc = json::parse(in);
    doc["cameras"][1]["fov"] = std::numbers::pi; // Surround 360: sees every direction
    doc["cameras"][0]["fov"] = std::numbers::pi / 2; // every direction in front
    auto rig = parseSurround360Rig(doc.dump(), "rig.json");
    REQUIRE(rig);
    CHECK(rig->cameras[1].fovRadians == Approx(rig->cameras[1].sensorFieldOfView()));
    CHECK(rig->cameras[0].fovRadians == Approx(rig->cameras[0].sensorFieldOfView()));
}

TEST_CASE("a Surround 360 fov past what its lens type can see is refused", "[calib][import]")
{
    std::ifstream in(fixtures / "surround360_rig.json");
    const json fixture = json::parse(in);
    json doc = fixture;
    doc["cameras"][0]["fov"] = 1.7;
    auto rig = parseSurround360Rig(doc.dump(), "rig.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "rig.json: $.cameras[0].fov: 1.7 is not an angle from the optical "
                                   "axis in (0, pi/2] radians for a RECTILINEAR camera");
    doc = fixture;
    doc["cameras"][1]["fov"] = 1e300;
    rig = parseSurround360Rig(doc.dump(), "rig.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "rig.json: $.cameras[1].fov: 1e+300 is not an angle from the optical "
                                   "axis in (0, pi] radians for an FTHETA camera");
}

TEST_CASE("a Surround 360 camera with a mirrored axis is refused", "[calib][import]")
{
    std::ifstream in(fixtures / "surround360_rig.json");
    json doc = json::parse(in);
    doc["cameras"][0]["focal"] = {1240.0, 1240.0};
    auto rig = parseSurround360Rig(doc.dump(), "rig.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("rig.json: $.cameras[0].focal: the signs of focal") == 0);
}

TEST_CASE("a Surround 360 camera without fov sees its whole sensor, as in Surround 360", "[calib][import]")
{
    std::ifstream in(fixtures / "surround360_rig.json");
    json doc = json::parse(in);
    doc["cameras"][1].erase("fov");
    auto rig = parseSurround360Rig(doc.dump(), "rig.json");
    REQUIRE(rig);
    CHECK(rig->cameras[1].fovRadians == Approx(rig->cameras[1].sensorFieldOfView()));
    CHECK(rig->cameras[1].fovRadians > 2 * 1.9);
}

TEST_CASE("rig values no lens has are refused in every format", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][2]["fx"] = 1e300;
    CHECK(camheadError(doc).find("variant.json: camera \"cam2\" (cameras[2]): fx: 1e+300 pixels is outside") == 0);
    doc = ring8();
    doc["cameras"][2]["distortion"] = {1e300, 0, 0, 0};
    CHECK(camheadError(doc).find("variant.json: camera \"cam2\" (cameras[2]): distortion[0]: 1e+300 is outside") == 0);
    doc = ring8();
    doc["cameras"][2]["position_m"] = {1e300, 0, 0};
    CHECK(camheadError(doc).find("variant.json: camera \"cam2\" (cameras[2]): position: 1e+300 m") == 0);
    doc = ring8();
    doc["cameras"][2]["vignetting"] = json::array({-1e300});
    CHECK(camheadError(doc).find("variant.json: camera \"cam2\" (cameras[2]): vignetting[0]: -1e+300 is outside") == 0);

    std::ifstream in(fixtures / "surround360_rig.json");
    json surround = json::parse(in);
    surround["cameras"][0]["resolution"] = {1e300, 2048};
    auto rig = parseSurround360Rig(surround.dump(), "rig.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "rig.json: $.cameras[0].resolution: sides must be integers from 1 to 65535");

    rig = parseKalibrCamchain(
        "cam0:\n  camera_model: pinhole\n  intrinsics: [400, 400, 320, 240]\n"
        "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [1e300, 480]\n",
        "chain.yaml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "chain.yaml: $.cam0.resolution: sides must be integers from 1 to 65535");
    rig = parseKalibrCamchain(
        "cam0:\n  camera_model: pinhole\n  intrinsics: [1e300, 400, 320, 240]\n"
        "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n  resolution: [640, 480]\n",
        "chain.yaml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("chain.yaml: camera \"cam0\" (cameras[0]): fx: 1e+300 pixels") == 0);

    rig = parseOpencvCalibration("image_width: 1e300\nimage_height: 480\n"
                                 "camera_matrix: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]\n",
                                 "cam.yml");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message() == "cam.yml: $.image_width: must be an integer from 1 to 65535");
}

TEST_CASE("a number that overflows a double in a rig is a JSON error, not an abort", "[calib][import]")
{
    std::string text = ring8().dump();
    const auto fx = text.find("\"fx\":");
    REQUIRE(fx != std::string::npos);
    text.insert(fx + 5, "1e999,\"fx_was\":");
    auto rig = parseCamheadRig(text, "big.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("big.json: not valid JSON: number overflow parsing '1e999'") == 0);
    rig = parseSurround360Rig("{\"cameras\": [{\"fov\": -1e999}]}", "s.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("s.json: not valid JSON: number overflow") == 0);
}

TEST_CASE("a rig file that never ends is refused at the text file cap", "[calib][import]")
{
    for (auto format : {RigFormat::camhead, RigFormat::opencv, RigFormat::kalibr, RigFormat::surround360}) {
        auto rig = loadRig("/dev/zero", format);
        REQUIRE_FALSE(rig);
        CHECK(rig.error().code() == Errc::refused);
        CHECK(rig.error().message().find("/dev/zero: larger than the limit of") == 0);
    }
}

TEST_CASE("format names map to formats and back", "[calib][import]")
{
    for (auto format : {RigFormat::camhead, RigFormat::opencv, RigFormat::kalibr, RigFormat::surround360})
        CHECK(rigFormatFromName(rigFormatName(format)) == format);
    CHECK_FALSE(rigFormatFromName("colmap"));
}

TEST_CASE("rotation angles beyond 360 degrees are refused in every format that has them", "[calib][import]")
{
    json doc = ring8();
    doc["cameras"][3]["rotation_ypr_deg"] = {1e300, 0, 0};
    CHECK(camheadError(doc) == "variant.json: $.cameras[3].rotation_ypr_deg[0]: 1e+300 degrees is outside -360 to 360");
    doc = ring8();
    doc["cameras"][3]["rotation_ypr_deg"] = {0, 0, -361};
    CHECK(camheadError(doc) == "variant.json: $.cameras[3].rotation_ypr_deg[2]: -361 degrees is outside -360 to 360");
    doc = ring8();
    doc["cameras"][3]["rotation_ypr_deg"] = {360, -360, 90};
    CHECK(parseCamheadRig(doc.dump(), "variant.json"));

    std::ifstream in(fixtures / "opencv_fisheye.json");
    json opencv = json::parse(in);
    opencv["rvec"]["data"] = {1e300, 0, 0};
    auto rig = parseOpencvCalibration(opencv.dump(), "cam.json");
    REQUIRE_FALSE(rig);
    CHECK(rig.error().message().find("cam.json: $.rvec: a rotation of ") == 0);
    CHECK(rig.error().message().find("degrees is outside -360 to 360") != std::string::npos);
    opencv["rvec"]["data"] = {3.0, 0, 0};
    CHECK(parseOpencvCalibration(opencv.dump(), "cam.json"));
    CHECK(Rig::isRotationAngle(-360));
    CHECK_FALSE(Rig::isRotationAngle(std::numeric_limits<double>::quiet_NaN()));
}

TEST_CASE("a camhead rig's gain and colour: optional, 1 by default, range-checked, written back", "[calib][import]")
{
    json doc = ring8();
    auto plain = parseCamheadRig(doc.dump(), "plain.json");
    REQUIRE(plain);
    CHECK(plain->cameras[0].gain == 1);
    CHECK(plain->cameras[0].colour == std::array<double, 3>{1, 1, 1});
    // Without the keys the writer writes none of them: today's files mean the same.
    CHECK(formatCamheadRig(*plain).find("\"gain\"") == std::string::npos);
    CHECK(formatCamheadRig(*plain).find("\"colour\"") == std::string::npos);
    doc["cameras"][2]["gain"] = 1.07;
    doc["cameras"][2]["colour"] = {0.95, 1.0, 1.1};
    auto rig = parseCamheadRig(doc.dump(), "gains.json");
    REQUIRE(rig);
    CHECK(rig->cameras[2].gain == 1.07);
    CHECK(rig->cameras[2].colour == std::array<double, 3>{0.95, 1.0, 1.1});
    CHECK(rig->cameras[1].gain == 1);
    // The gain shapes the LUT (its contribution gains), so it is in the hash; the colour is not.
    CHECK(rig->calibrationHash() != plain->calibrationHash());
    auto again = parseCamheadRig(formatCamheadRig(*rig), "again.json");
    REQUIRE(again);
    CHECK(again->cameras[2].gain == 1.07);
    CHECK(again->cameras[2].colour == rig->cameras[2].colour);
    CHECK(again->calibrationHash() == rig->calibrationHash());
    json colourOnly = ring8();
    colourOnly["cameras"][0]["colour"] = {1.2, 1.0, 0.8};
    auto coloured = parseCamheadRig(colourOnly.dump(), "colour.json");
    REQUIRE(coloured);
    CHECK(coloured->calibrationHash() == plain->calibrationHash());

    json bad = ring8();
    bad["cameras"][1]["gain"] = 0.05;
    CHECK(camheadError(bad).find("camera \"cam1\" (cameras[1]): gain: 0.05 is outside 0.1 to 10") != std::string::npos);
    bad = ring8();
    bad["cameras"][1]["gain"] = -1;
    CHECK(camheadError(bad).find("gain") != std::string::npos);
    bad = ring8();
    bad["cameras"][1]["colour"] = {1.0, 11.0, 1.0};
    CHECK(camheadError(bad).find("colour[1]: 11 is outside 0.1 to 10") != std::string::npos);
    bad = ring8();
    bad["cameras"][1]["colour"] = {1.0, 1.0};
    CHECK(camheadError(bad).find("$.cameras[1].colour") != std::string::npos);
    bad = ring8();
    bad["cameras"][1]["gain"] = "1.0";
    CHECK(camheadError(bad).find("$.cameras[1].gain") != std::string::npos);
}
