// A calibrated multi-camera rig: its cameras, their validation and the calibration hash.
#pragma once

#include "camhead/calib/camera.hpp"
#include "camhead/hal/result.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::calib {

class Rig {
public:
    std::string name;
    std::string description;
    std::vector<Camera> cameras;

    // Checks every camera: finite numbers, positive focal lengths and sizes, a
    // principal point on the sensor, an orthonormal right-handed rotation
    // (within kRotationTolerance), a field of view its lens model can image,
    // unique ids. The error names the camera and the field.
    Status validate() const;

    // FNV-1a 64 over every parameter that shapes a LUT (ids, models, sizes,
    // intrinsics, distortion, rotation, position, fov, vignetting, bit
    // patterns of the doubles): LUTs built from the same calibration carry it.
    std::uint64_t calibrationHash() const;

    const Camera* find(const std::string& id) const;

    static constexpr double kRotationTolerance = 1e-6;
    static constexpr int kMaxSensorSide = 65535;
};

} // namespace camhead::calib
