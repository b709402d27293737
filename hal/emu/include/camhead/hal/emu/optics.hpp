// What an emulated sensor needs of its lens: the ray of each pixel and its vignetting.
#pragma once

#include "camhead/hal/emu/scene.hpp"

namespace camhead::hal::emu {

// Implemented above the HAL from the rig calibration (the emulated head
// adapts the calibrated camera model), so the models need no calibration code.
class SensorOptics {
public:
    virtual ~SensorOptics() = default;
    // Resolution the calibration is for (the sensor's output mode).
    virtual int width() const = 0;
    virtual int height() const = 0;
    // World direction seen by pixel centre (px, py); false outside the lens's field.
    virtual bool pixelRay(double px, double py, Direction& direction) const = 0;
    // Relative illumination at the pixel, (0, 1].
    virtual double vignetting(double px, double py) const = 0;
};

// Sensor physics shared by the sensor models.
struct SensorPhysics {
    double fullWellElectrons = 4500; // at unity gain, white level
    double readNoiseElectrons = 2.5;
    unsigned adcBits = 10;
    unsigned blackLevel = 64; // DN added before clipping
    bool noise = true;
    std::uint64_t seed = 1;
};

} // namespace camhead::hal::emu
