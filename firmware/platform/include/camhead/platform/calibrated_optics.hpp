// A rig camera as the optics of an emulated sensor.
#pragma once

#include "camhead/calib/camera.hpp"
#include "camhead/hal/emu/optics.hpp"

namespace camhead::platform {

// The calibrated model is the truth the emulated sensor images through, so a
// LUT built from the same rig must reproduce the scene.
class CalibratedOptics final : public hal::emu::SensorOptics {
public:
    explicit CalibratedOptics(calib::Camera camera) : camera_(std::move(camera)) {}

    int width() const override { return camera_.width; }
    int height() const override { return camera_.height; }
    bool pixelRay(double px, double py, hal::emu::Direction& direction) const override;
    double vignetting(double px, double py) const override;
    // The camera's gain times its colour gains.
    std::array<double, 3> channelSensitivity() const override;

private:
    calib::Camera camera_;
};

} // namespace camhead::platform
