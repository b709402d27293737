// The camhead rig JSON (schema camhead-rig/1): reader and writer.
#include "camhead/calib/rig_import.hpp"

#include "camhead/base/json.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace camhead::calib {

using nlohmann::json;

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr const char* kSchema = "camhead-rig/1";

std::size_t distortionCount(LensModel model)
{
    switch (model) {
    case LensModel::pinhole: return 5;
    case LensModel::fisheye: return 4;
    case LensModel::ftheta: return 2;
    }
    return 0;
}

void readRotation(JsonReader& r, const json& item, const std::string& path, Camera& camera)
{
    const bool hasYpr = item.contains("rotation_ypr_deg");
    const bool hasMatrix = item.contains("rotation_matrix");
    if (hasYpr == hasMatrix) {
        r.problem(path, "needs exactly one of rotation_ypr_deg and rotation_matrix");
        return;
    }
    if (hasYpr) {
        const auto ypr = r.numbers(item, path, "rotation_ypr_deg", true, 3, 3);
        for (std::size_t i = 0; i < ypr.size(); ++i)
            if (!Rig::isRotationAngle(ypr[i])) {
                char degrees[32];
                std::snprintf(degrees, sizeof degrees, "%g", ypr[i]);
                r.problem(path + ".rotation_ypr_deg[" + std::to_string(i) + "]",
                          std::string(degrees) + " degrees is outside -360 to 360");
                return;
            }
        if (ypr.size() == 3)
            camera.rotation = Camera::rotationFromYawPitchRoll(ypr[0] * kDegree, ypr[1] * kDegree,
                                                               ypr[2] * kDegree);
        return;
    }
    const json& rows = item["rotation_matrix"];
    const std::string where = path + ".rotation_matrix";
    if (!rows.is_array() || rows.size() != 3) {
        r.problem(where, "expected 3 rows of 3 numbers");
        return;
    }
    for (std::size_t row = 0; row < 3; ++row) {
        json holder = {{"row", rows[row]}};
        const auto values = r.numbers(holder, where, "row", true, 3, 3);
        if (values.size() != 3)
            return;
        for (std::size_t col = 0; col < 3; ++col)
            camera.rotation(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(col)) =
                values[col];
    }
}

Camera readCamera(JsonReader& r, const json& item, const std::string& path)
{
    Camera camera;
    r.onlyKeys(item, path,
               {"id", "model", "resolution", "fx", "fy", "cx", "cy", "distortion",
                "rotation_ypr_deg", "rotation_matrix", "position_m", "fov_deg", "vignetting",
                "gain", "colour", "description"});
    camera.id = r.string(item, path, "id", true);
    const auto modelName = r.string(item, path, "model", true);
    if (r.failed())
        return camera;
    const auto model = lensModelFromName(modelName);
    if (!model) {
        r.problem(path + ".model",
                  "unknown lens model \"" + modelName + "\" (known: pinhole, fisheye, ftheta)");
        return camera;
    }
    camera.model = *model;
    const auto resolution = r.numbers(item, path, "resolution", true, 2, 2);
    if (resolution.size() == 2) {
        for (double side : resolution)
            if (!Rig::isSensorSide(side))
                r.problem(path + ".resolution", "sides must be integers from 1 to 65535");
        if (!r.failed()) {
            camera.width = static_cast<int>(resolution[0]);
            camera.height = static_cast<int>(resolution[1]);
        }
    }
    camera.fx = r.number(item, path, "fx", true);
    camera.fy = r.number(item, path, "fy", true);
    camera.cx = r.number(item, path, "cx", true);
    camera.cy = r.number(item, path, "cy", true);
    const auto distortion =
        r.numbers(item, path, "distortion", false, 0, distortionCount(camera.model));
    for (std::size_t i = 0; i < distortion.size(); ++i)
        camera.distortion[i] = distortion[i];
    readRotation(r, item, path, camera);
    const auto position = r.numbers(item, path, "position_m", true, 3, 3);
    if (position.size() == 3)
        camera.position = Eigen::Vector3d(position[0], position[1], position[2]);
    const auto vignetting = r.numbers(item, path, "vignetting", false, 0, 3);
    for (std::size_t i = 0; i < vignetting.size(); ++i)
        camera.vignetting[i] = vignetting[i];
    if (item.contains("gain"))
        camera.gain = r.number(item, path, "gain", true);
    if (item.contains("colour")) {
        const auto colour = r.numbers(item, path, "colour", true, 3, 3);
        for (std::size_t i = 0; i < colour.size(); ++i)
            camera.colour[i] = colour[i];
    }
    if (!r.failed()) {
        camera.fovRadians = item.contains("fov_deg")
                                ? r.number(item, path, "fov_deg", true) * kDegree
                                : camera.sensorFieldOfView();
    }
    return camera;
}

std::string describe(const Error& error, const std::string& source)
{
    return source + ": " + error.message();
}

} // namespace

Result<Rig> parseCamheadRig(const std::string& text, const std::string& source)
{
    auto parsed = parseJsonDocument(text, source);
    if (!parsed)
        return fail(parsed.error());
    const json& root = *parsed;
    JsonReader r(source);
    r.onlyKeys(root, "$", {"schema", "name", "description", "cameras"});
    const auto schema = r.string(root, "$", "schema", true);
    if (!r.failed() && schema != kSchema)
        r.problem("$.schema", "\"" + schema + "\" is not " + kSchema);
    Rig rig;
    rig.name = r.string(root, "$", "name", true);
    rig.description = r.string(root, "$", "description", false);
    const json* cameras = r.member(root, "$", "cameras", true);
    if (cameras && !cameras->is_array())
        r.problem("$.cameras", "expected an array");
    for (std::size_t i = 0; !r.failed() && cameras && i < cameras->size(); ++i)
        rig.cameras.push_back(readCamera(r, (*cameras)[i], "$.cameras[" + std::to_string(i) + "]"));
    if (r.failed())
        return fail(r.error());
    if (auto status = rig.validate(); !status)
        return fail(status.error().code(), describe(status.error(), source));
    return rig;
}

std::string formatCamheadRig(const Rig& rig)
{
    json root = {{"schema", kSchema}, {"name", rig.name}};
    if (!rig.description.empty())
        root["description"] = rig.description;
    json cameras = json::array();
    for (const auto& c : rig.cameras) {
        json rotation = json::array();
        for (int row = 0; row < 3; ++row)
            rotation.push_back({c.rotation(row, 0), c.rotation(row, 1), c.rotation(row, 2)});
        json distortion = json::array();
        for (std::size_t i = 0; i < distortionCount(c.model); ++i)
            distortion.push_back(c.distortion[i]);
        cameras.push_back({{"id", c.id},
                           {"model", lensModelName(c.model)},
                           {"resolution", {c.width, c.height}},
                           {"fx", c.fx},
                           {"fy", c.fy},
                           {"cx", c.cx},
                           {"cy", c.cy},
                           {"distortion", distortion},
                           {"rotation_matrix", rotation},
                           {"position_m", {c.position.x(), c.position.y(), c.position.z()}},
                           {"fov_deg", c.fovRadians / kDegree},
                           {"vignetting", c.vignetting}});
        // Written only when they say something, so a rig without them writes as before.
        if (c.gain != 1)
            cameras.back()["gain"] = c.gain;
        if (c.colour != std::array<double, 3>{1, 1, 1})
            cameras.back()["colour"] = c.colour;
    }
    root["cameras"] = cameras;
    return root.dump(2) + "\n";
}

} // namespace camhead::calib
