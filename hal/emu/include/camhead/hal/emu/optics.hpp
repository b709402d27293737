// What an emulated sensor needs of its lens: the ray of each pixel and its vignetting.
#pragma once

#include "camhead/hal/emu/scene.hpp"

#include <array>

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
    // The sensor's sensitivity to the scene's red, green and blue, relative to a nominal
    // sensor (the rig camera's gain times its colour gains): the same over the frame.
    virtual std::array<double, 3> channelSensitivity() const { return {1, 1, 1}; }
};

// Sensor physics shared by the sensor models.
struct SensorPhysics {
    double fullWellElectrons = 4500; // at unity gain, white level
    double readNoiseElectrons = 2.5;
    unsigned adcBits = 10;
    unsigned blackLevel = 64; // DN added before clipping
    bool noise = true;
    std::uint64_t seed = 1;
    // Response non-linearity: the linear signal x (fraction of the range
    // above black, after gain) becomes the code fraction x^responseExponent,
    // so codes are black + (white - black) * x^responseExponent. 1 is linear;
    // below 1 a gamma-like curve that lifts the shadows.
    double responseExponent = 1.0;

    // Code fraction above black for linear signal x, and back.
    double respond(double x) const;
    double inverseRespond(double codeFraction) const;
};

} // namespace camhead::hal::emu
