// Per-camera gain and white balance from the overlaps of one capture (issue #20 item 4): what
// neighbouring cameras record of the same directions, compared after each one's vignetting
// correction, gives every camera's sensitivity relative to the others (camhead-calib
// photometric, on frames camheadd --output raw:DIR wrote).
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/base/result.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace camhead::calib {

// One camera's frame as the receiver delivered it: interleaved R, G, B linear codes.
struct PhotometricFrame {
    int width = 0; // 0: no frame of this camera (it is not fitted and keeps the rig's values)
    int height = 0;
    std::span<const std::uint16_t> rgb; // width * height * 3 codes
    unsigned black = 64;                // black level in codes
    unsigned white = 1023;              // the largest code
    // The frame's exposure times its analog x digital gain, in any unit the same for every
    // camera of the capture: codes above black are divided by it (cameras exposed apart).
    double exposure = 1;
};

struct PhotometricOptions {
    std::size_t directions = 40000; // a Fibonacci sphere of this many directions is sampled
    unsigned darkCodes = 8;         // a sample within this many codes above black is too dark
    double clippedFraction = 0.97;  // ... above this fraction of white, clipped
    // A sample whose 5 x 5 neighbourhood varies by more than this (max / min - 1 of either
    // camera's green codes above black) is left out: in texture a small
    // registration error between the cameras is a large brightness difference.
    double maxLocalContrast = 0.15;
    int edgeMargin = 3;                 // pixels kept from the sensor border (demosaic, neighbourhood)
    std::size_t minPairSamples = 20;    // a pair with fewer samples is not used
    double outlierSigmas = 3;           // after a first solve, samples this many RMS off are dropped
};

struct CameraPhotometry {
    std::string id;
    bool fitted = false;       // false: no frame, or no overlap connecting it to the others
    double gain = 1;           // sensitivity relative to the rig's mean camera
    std::array<double, 3> colour{1, 1, 1}; // r, g, b relative to its gain (their geometric mean is 1)
    std::size_t samples = 0;   // samples in overlaps with this camera (after outliers)
    double mismatchBeforePercent = 0; // RMS over its samples and channels of a_i / a_j - 1
    double mismatchAfterPercent = 0;  // with the rig's photometry, then with the fitted one
};

struct PhotometricPair {
    std::size_t a = 0, b = 0; // camera indices
    std::size_t samples = 0;
};

struct PhotometricFit {
    std::vector<CameraPhotometry> cameras; // in rig order
    std::vector<PhotometricPair> pairs;    // the overlap pairs used
    std::size_t samples = 0;
    std::size_t outliers = 0;
    double mismatchBeforePercent = 0; // over every sample of every pair, all channels
    double mismatchAfterPercent = 0;
};

// For each direction of the sphere seen by two or more cameras with a frame (inside their
// field-of-view cone and edgeMargin inside the sensor), every pair of them gives a sample:
// both frames bilinearly sampled at the projections, codes above black over the exposure, times
// the rig's own vignetting correction (Camera::vignettingGain), leaving out dark, clipped and
// textured samples. Per channel c, the log sensitivities s_ic minimise
// sum over samples (log a_ic - log a_jc - (s_ic - s_jc))^2 (a linear least-squares problem on
// the overlap graph, solved twice: the second time without the samples more than
// outlierSigmas RMS off), with the gauge that the fitted cameras keep the rig's mean log
// sensitivity log(gain x colour_c) over the same cameras, per channel: the overlaps tell
// cameras apart, not the absolute level or white point (from a nominal rig, all 1: the mean
// log gain and each channel's mean log colour are 0), and a camera left out stays on the
// fitted cameras' scale. Then gain_i = exp(mean_c s_ic), colour_ic = exp(s_ic - mean_c s_ic). Only the cameras connected by
// pairs to the largest connected group are fitted. Codes are taken as linear (a sensor with a
// response curve needs it undone first). Errors: invalid_argument when `frames` is not one
// per camera or a frame's size is not its camera's; not_found when fewer than two cameras
// overlap with enough samples.
Result<PhotometricFit> fitPhotometry(const Rig& rig, std::span<const PhotometricFrame> frames,
                                     const PhotometricOptions& options = {});

// The rig with each fitted camera's gain and colour replaced by the fit's.
Rig applyPhotometry(const Rig& rig, const PhotometricFit& fit);

} // namespace camhead::calib
