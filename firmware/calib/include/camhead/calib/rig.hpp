// A calibrated multi-camera rig: its cameras, their validation and the calibration hash.
#pragma once

#include "camhead/calib/camera.hpp"
#include "camhead/base/result.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::calib {

class Rig {
public:
    std::string name;
    std::string description;
    std::vector<Camera> cameras;

    // Checks every camera: finite numbers, sizes from 1 to kMaxSensorSide, focal
    // lengths between kMinFocalPerSide and kMaxFocalPerSide times the longer sensor
    // side, a principal point on the sensor, distortion coefficients within
    // +-kMaxDistortion, a position within kMaxPositionMetres of the rig centre,
    // vignetting coefficients within +-kMaxVignetting, a gain and colour gains from
    // kMinPhotometricGain to kMaxPhotometricGain, an orthonormal right-handed
    // rotation (within kRotationTolerance), a field of view its lens model can
    // image, unique ids. The error names the camera and the field.
    Status validate() const;

    // FNV-1a 64 over every parameter that shapes a LUT (ids, models, sizes,
    // intrinsics, distortion, rotation, position, fov, vignetting, the gain when
    // it is not 1; bit patterns of the doubles): LUTs built from the same
    // calibration carry it. The colour gains are not in it (no LUT holds them).
    std::uint64_t calibrationHash() const;

    const Camera* find(const std::string& id) const;

    // The same rig (geometry, vignetting, photometry) with every sensor `divisor` times smaller:
    // sides divided (rounded down), focal lengths divided, the principal point moved with the
    // pixel centres (cx' = (cx + 0.5) / divisor - 0.5). For small emulated rigs in tests.
    Rig downscaled(int divisor) const;

    // Whether a number read from a file is a sensor side (an integer from 1 to
    // kMaxSensorSide): checked before it is converted to int.
    static bool isSensorSide(double value);

    // Whether a rotation angle read from a file (yaw, pitch or roll; the angle of an OpenCV
    // Rodrigues vector) is within +-kMaxRotationDegrees: a rig holds only rotation matrices,
    // so every format's reader checks its angles with this before converting them (1e300
    // degrees made a valid-looking matrix of rounding noise).
    static bool isRotationAngle(double degrees);

    static constexpr double kRotationTolerance = 1e-6;
    static constexpr int kMaxSensorSide = 65535;
    // Bounds no real lens comes near (a 0.06-degree telephoto, a fisheye whose
    // 360-degree image circle is a few pixels wide) but that refuse nonsense
    // such as 1e300, which would overflow the projection arithmetic.
    static constexpr double kMinFocalPerSide = 1e-3;
    static constexpr double kMaxFocalPerSide = 1e3;
    static constexpr double kMaxDistortion = 1e3;
    static constexpr double kMaxPositionMetres = 1e3;
    static constexpr double kMaxVignetting = 1e2;
    static constexpr double kMaxRotationDegrees = 360;
    // A camera 10 times more or less sensitive than its neighbours (or one colour channel) is
    // a fault or a different part, not a calibration; the LUT's u2.8 gain reaches 4 at most.
    static constexpr double kMinPhotometricGain = 0.1;
    static constexpr double kMaxPhotometricGain = 10;
};

} // namespace camhead::calib
