// One calibrated camera of a rig: intrinsics, lens model, pose, field of view, vignetting.
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace camhead::calib {

// Lens models. Pixel coordinates put (0, 0) at the centre of the top-left
// pixel; the camera frame has x right, y down and z along the optical axis.
enum class LensModel {
    pinhole, // radial-tangential (Brown-Conrady): k1 k2 p1 p2 k3
    fisheye, // equidistant (Kannala-Brandt, OpenCV fisheye): k1 k2 k3 k4 on theta
    ftheta,  // r = f * theta * (1 + k1 theta^2 + k2 theta^4)
};

std::string_view lensModelName(LensModel model);
std::optional<LensModel> lensModelFromName(std::string_view name);

class Camera {
public:
    std::string id;
    LensModel model = LensModel::pinhole;
    int width = 0;
    int height = 0;
    double fx = 0, fy = 0, cx = 0, cy = 0;
    // pinhole: k1 k2 p1 p2 k3; fisheye: k1 k2 k3 k4 (5th unused); ftheta: k1 k2.
    std::array<double, 5> distortion{};
    // World-from-camera rotation: its columns are the camera's x (image right),
    // y (image down) and z (optical axis) in the world frame (z up, x forward).
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d position = Eigen::Vector3d::Zero(); // metres, world frame
    double fovRadians = 0;                              // full cone angle alpha
    // Relative falloff V(rho) = 1 + v1 rho^2 + v2 rho^4 + v3 rho^6, rho the
    // distance to the principal point over the half diagonal; gain = 1 / V.
    std::array<double, 3> vignetting{};
    // Photometric: the camera's sensitivity relative to the rig's nominal camera (its signal is
    // gain times what a gain-1 camera records of the same radiance), and the relative
    // sensitivities of its red, green and blue channels on top of that (white balance). Both
    // describe the camera, like the vignetting falloff: the LUT stores the correction
    // (1 / gain); the datapath has no per-camera colour gain (bsp/rigs/README.md).
    double gain = 1;
    std::array<double, 3> colour{1, 1, 1};

    Eigen::Vector3d opticalAxis() const { return rotation.col(2); }

    // Subpixel position of the world direction `direction` (unit), or nothing
    // when the lens model cannot image it (behind a pinhole, past the
    // monotonic range of the distortion polynomial). Does not check the sensor.
    std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& direction) const;
    // Same, for a direction already in the camera frame.
    std::optional<Eigen::Vector2d> projectCameraFrame(const Eigen::Vector3d& ray) const;

    // Unit world direction seen at `pixel` (inverse of project).
    Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;
    Eigen::Vector3d unprojectCameraFrame(const Eigen::Vector2d& pixel) const;

    // Inside the sensor with room for a bilinear sample: 0 <= x <= w-1, 0 <= y <= h-1.
    bool inSensor(const Eigen::Vector2d& pixel) const
    {
        return pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() <= width - 1 && pixel.y() <= height - 1;
    }
    // Inside the field-of-view cone: direction . t > cos(alpha / 2).
    bool inFieldOfView(const Eigen::Vector3d& direction) const;

    // Gain that undoes the vignetting falloff at `pixel` (>= 1 for a falloff).
    double vignettingGain(const Eigen::Vector2d& pixel) const;
    // What the LUT multiplies a contribution by: the vignetting correction divided by the
    // camera's gain, so every camera's samples come out at the rig's common level.
    double correctionGain(const Eigen::Vector2d& pixel) const { return vignettingGain(pixel) / gain; }

    // The widest angle from the optical axis that the sensor images (corners
    // and edge midpoints), doubled: the field of view the sensor itself allows.
    double sensorFieldOfView() const;

    // Yaw about world z (towards +y), pitch up, roll clockwise about the
    // optical axis seen from behind; yaw = pitch = roll = 0 looks along +x.
    static Eigen::Matrix3d rotationFromYawPitchRoll(double yaw, double pitch, double roll);

private:
    // Distorted normalized image coordinates of a camera-frame ray.
    std::optional<Eigen::Vector2d> distort(const Eigen::Vector3d& ray) const;
};

} // namespace camhead::calib
