// Frames of a truth rig for rig-calibration tests and the sweep: each camera rendered in-process
// through the emulator's own sensor renderer (hal::emu::SensorRenderer, as camheadd
// --emu-truth-rig does; no noise, unity gain, the reference exposure, mono), then to 8-bit grey
// the way camhead-calib rig converts a raw capture. The camera stands in as the sensor's optics
// the way platform::CalibratedOptics does it (not linked: the tests stay below the platform).
#pragma once

#include "camhead/calib/rig_calibration.hpp"
#include "camhead/hal/emu/scene.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"
#include "camhead/image/image.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace camhead::test {

// A rig camera as a sensor's optics: pixel centres at +0.5 there, at integers in calib.
class CameraOptics final : public hal::emu::SensorOptics {
public:
    explicit CameraOptics(const calib::Camera& camera) : camera_(camera) {}
    int width() const override { return camera_.width; }
    int height() const override { return camera_.height; }
    bool pixelRay(double px, double py, hal::emu::Direction& direction) const override
    {
        const Eigen::Vector3d d = camera_.unproject({px - 0.5, py - 0.5});
        direction = {d.x(), d.y(), d.z()};
        return d.allFinite() && camera_.inFieldOfView(d);
    }
    double vignetting(double px, double py) const override
    {
        const double gain = camera_.vignettingGain({px - 0.5, py - 0.5});
        return gain > 0 ? 1.0 / gain : 1.0;
    }

private:
    const calib::Camera& camera_;
};

// The shared 360-degree photo as a radiance map.
inline std::shared_ptr<hal::emu::RadianceMap> loadScene(const std::string& file)
{
    auto scene = image::readLinear(file);
    if (!scene || scene->channels != 3)
        throw std::runtime_error("cannot read scene " + file);
    return std::make_shared<hal::emu::RadianceMap>(scene->width, scene->height, std::move(scene->samples));
}

// What camera `truth` records of the scene, as 8-bit grey: sqrt of the signal above black.
inline calib::GreyImage renderGrey(const calib::Camera& truth, const hal::emu::RadianceMap& scene)
{
    const CameraOptics optics(truth);
    hal::emu::SensorRenderer renderer;
    renderer.prepare(optics, &scene, false);
    hal::emu::SensorPhysics physics;
    physics.noise = false;
    std::vector<std::uint16_t> codes(std::size_t(truth.width) * std::size_t(truth.height));
    renderer.render(physics, 1, [](int) { return 1.0; }, 1.0, nullptr, codes);
    calib::GreyImage grey{truth.width, truth.height, std::vector<std::uint8_t>(codes.size())};
    const double white = double((1u << physics.adcBits) - 1);
    for (std::size_t i = 0; i < codes.size(); ++i) {
        const double x = std::clamp((codes[i] - double(physics.blackLevel)) / (white - physics.blackLevel), 0.0, 1.0);
        grey.pixels[i] = std::uint8_t(std::lround(255 * std::sqrt(x)));
    }
    return grey;
}

inline calib::RigCapture renderCapture(const calib::Rig& truth, const hal::emu::RadianceMap& scene)
{
    calib::RigCapture capture;
    for (const auto& c : truth.cameras)
        capture.push_back(renderGrey(c, scene));
    return capture;
}

} // namespace camhead::test
