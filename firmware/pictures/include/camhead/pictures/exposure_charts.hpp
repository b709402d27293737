// Charts of the exposure loop and of the radiometric calibration: exposure time and
// analogue gain per camera over the frames, and a camera response curve g(z).
#pragma once

#include "camhead/exposure/response.hpp"
#include "camhead/image/image.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace camhead::pictures {

// One camera's setting at one frame.
struct ExposureSample {
    std::int64_t frame = 0;
    double exposureUs = 0; // exposure time, microseconds
    double gain = 1;       // analogue gain, 1 = unity
};

// One camera's settings over the frames, in frame order.
struct CameraExposure {
    std::string name; // the legend's label, e.g. "cam 0"
    std::vector<ExposureSample> samples;
};

// Two charts stacked, sharing the frame axis: "exposure (µs)" per camera (a log axis
// when the values span more than a factor of 20), then "gain (x)", and one legend of
// the cameras below. `width` is the image's width; each chart is width * 9 / 20 high.
image::Image8 exposureChart(std::span<const CameraExposure> cameras, int width = 900);

// g(z) (ln exposure) over the pixel value z = 0..levels-1, one series per channel
// (one channel: "g(z)" in grey; three: "R", "G", "B"; otherwise "channel N").
image::Image8 responseChart(const exposure::ResponseCurve& curve, int width = 900, int height = 540);

} // namespace camhead::pictures
