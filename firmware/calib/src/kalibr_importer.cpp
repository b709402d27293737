// Kalibr camchain YAML: cam0..camN with pinhole intrinsics, radtan/equidistant distortion, chained T_cn_cnm1.
#include "camhead/calib/rig_import.hpp"

#include "yaml_reader.hpp"

#include <Eigen/LU>

namespace camhead::calib {

namespace {

// Kalibr poses are relative to cam0; cam0 is placed looking along +x, level.
Camera readCamera(YamlReader& r, const YAML::Node& map, const std::string& path,
                  const std::string& id)
{
    Camera camera;
    camera.id = id;
    const auto projection = r.string(map, path, "camera_model", true);
    if (!r.failed() && projection != "pinhole")
        r.problem(path + ".camera_model",
                  "\"" + projection + "\" is not supported (known: pinhole)");
    const auto intrinsics = r.numbers(map, path, "intrinsics", true, 4, 4);
    const auto distortionModel = r.string(map, path, "distortion_model", true);
    if (r.failed())
        return camera;
    camera.fx = intrinsics[0];
    camera.fy = intrinsics[1];
    camera.cx = intrinsics[2];
    camera.cy = intrinsics[3];
    if (distortionModel == "radtan") {
        const auto d = r.numbers(map, path, "distortion_coeffs", true, 4, 4);
        for (std::size_t i = 0; i < d.size(); ++i)
            camera.distortion[i] = d[i]; // k1 k2 r1 r2 = k1 k2 p1 p2
    } else if (distortionModel == "equidistant") {
        camera.model = LensModel::fisheye;
        const auto d = r.numbers(map, path, "distortion_coeffs", true, 4, 4);
        for (std::size_t i = 0; i < d.size(); ++i)
            camera.distortion[i] = d[i];
    } else {
        r.problem(path + ".distortion_model", "\"" + distortionModel +
                                                  "\" is not supported (known: radtan, equidistant)");
    }
    const auto resolution = r.numbers(map, path, "resolution", true, 2, 2);
    if (resolution.size() == 2) {
        if (!Rig::isSensorSide(resolution[0]) || !Rig::isSensorSide(resolution[1])) {
            r.problem(path + ".resolution", "sides must be integers from 1 to 65535");
            return camera;
        }
        camera.width = static_cast<int>(resolution[0]);
        camera.height = static_cast<int>(resolution[1]);
    }
    return camera;
}

// T_cn_cnm1 maps points of camera n-1 into camera n.
std::optional<Eigen::Matrix4d> readChainTransform(YamlReader& r, const YAML::Node& map,
                                                  const std::string& path)
{
    auto t = r.matrix(map, path, "T_cn_cnm1", true);
    if (!t)
        return std::nullopt;
    if (t->rows != 4 || t->cols != 4) {
        r.problem(path + ".T_cn_cnm1", "expected a 4x4 matrix");
        return std::nullopt;
    }
    return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(t->data.data());
}

} // namespace

Result<Rig> parseKalibrCamchain(const std::string& text, const std::string& source)
{
    auto root = YamlReader::parse(text, source);
    if (!root)
        return fail(root.error());
    if (!root->IsMap() || !(*root)["cam0"])
        return fail(Errc::parse, source + ": $: expected a camchain with cam0, cam1, ...");
    YamlReader r(source);
    Rig rig;
    rig.name = std::filesystem::path(source).stem().string();
    const Eigen::Matrix3d worldFromCam0 = Camera::rotationFromYawPitchRoll(0, 0, 0);
    Eigen::Matrix4d camFromCam0 = Eigen::Matrix4d::Identity();
    for (int n = 0; !r.failed(); ++n) {
        const std::string id = "cam" + std::to_string(n);
        const YAML::Node map = (*root)[id];
        if (!map)
            break;
        const std::string path = "$." + id;
        Camera camera = readCamera(r, map, path, id);
        if (n > 0) {
            const auto step = readChainTransform(r, map, path);
            if (!step)
                break;
            camFromCam0 = *step * camFromCam0;
        }
        const Eigen::Matrix4d cam0FromCam = camFromCam0.inverse();
        camera.rotation = worldFromCam0 * cam0FromCam.topLeftCorner<3, 3>();
        camera.position = worldFromCam0 * cam0FromCam.topRightCorner<3, 1>();
        if (!r.failed())
            camera.fovRadians = camera.sensorFieldOfView();
        rig.cameras.push_back(camera);
    }
    if (r.failed())
        return fail(r.error());
    if (auto status = rig.validate(); !status)
        return fail(status.error().code(), source + ": " + status.error().message());
    return rig;
}

} // namespace camhead::calib
