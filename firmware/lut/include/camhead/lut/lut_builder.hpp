// Builds a stitcher LUT from a rig and a panorama grid: selection, projection, K strongest, fixed-point weights.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/hal/result.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <cstdint>
#include <vector>

namespace camhead::lut {

struct BuildOptions {
    BlendMode blend = BlendMode::gaussian;
    int k = 2;                 // contributions kept per output pixel, 1..maxK
    int maxK = 4;              // the IP's ceiling (panohead capability max_contributions)
    double sigmaD = 200;       // Gaussian blending spread, source pixels
    double sigmaR = 1.0 / 30;  // adaptive Gaussian range term, fraction of full scale
    double confidenceThreshold = 0.9; // range term applies where max omega . t is below it
    int threads = 0;           // 0: one per core
    bool recordOverlap = false; // keep the number of cameras that see each pixel
};

struct BuildStats {
    std::uint64_t uncoveredPixels = 0;
    std::uint64_t contributions = 0; // stored non-empty slots
    double positionErrorMax = 0;     // source pixels, stored u12.4 against the exact projection
    double positionErrorMean = 0;
    std::vector<std::uint8_t> overlap; // W x H, cameras seeing each pixel (recordOverlap)
};

struct BuildResult {
    Lut lut;
    BuildStats stats;
};

// Output pixel direction omega is seen by camera i when omega . t_i >
// cos(alpha_i / 2) and its projection lands inside the sensor. Raw weights:
//   nearest   1 for the camera with the largest omega . t, nothing else;
//   feather   distance to the nearest image border (or to the edge of the
//             field-of-view cone, whichever is closer), in source pixels;
//   gaussian  exp(-r^2 / 2 sigma_d^2), r = f_i |t_i - (t_i . omega) omega| the
//             thesis's distance of the projected camera centre to the observer
//             on the omega-plane for cameras on the unit sphere, in source pixels
//             (past 90 degrees, r = f_i (2 - sin) keeps it growing).
// The k strongest are kept, normalized and quantized to sum to exactly 1.0.
// The header records sigma_d, sigma_r and the threshold quantized, and the
// build uses those quantized values, so `verify` reproduces the bytes.
// Deterministic: the bytes do not depend on the thread count.
Result<BuildResult> buildLut(const calib::Rig& rig, const PanoramaGrid& grid,
                             const BuildOptions& options);

} // namespace camhead::lut
