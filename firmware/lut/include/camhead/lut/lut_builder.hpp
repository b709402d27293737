// Builds a stitcher LUT from a rig and a panorama grid: selection, projection, K strongest, fixed-point weights.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/base/result.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <cstdint>
#include <vector>

namespace camhead::lut {

// Revision of the builder's output: bumped whenever the same rig, grid and options give
// other bytes (2: positions interpolated along rows between exact projections). LUT
// caches key on it, so a cached LUT is always what this builder would write.
inline constexpr int kBuilderRevision = 2;

struct BuildOptions {
    BlendMode blend = BlendMode::gaussian;
    int k = 2;                 // contributions kept per output pixel, 1..maxK
    int maxK = 4;              // the IP's ceiling (panohead capability max_contributions)
    double sigmaD = 200;       // Gaussian blending spread, source pixels
    // Adaptive Gaussian range term, fraction of full scale; 0: the stitcher applies none
    // (plain Gaussian; the range bits are still set). See lut-format.md.
    double sigmaR = 1.0 / 30;
    double confidenceThreshold = 0.9; // range bit 38 where max omega . t is below it (0: nowhere)
    int threads = 0;           // 0: one per core
    bool recordOverlap = false; // keep the number of cameras that see each pixel
    // Project every contribution exactly instead of interpolating along the
    // row between exact projections (see buildLut): slower, the reference.
    bool exactProjection = false;
};

struct BuildStats {
    std::uint64_t uncoveredPixels = 0;
    std::uint64_t contributions = 0; // stored non-empty slots
    // Source pixels, stored u12.4 against the exact projection: the
    // quantization error plus, for interpolated positions, twice the
    // interpolation error measured at the midpoint of their row segment (an
    // upper estimate; below kMaxPositionError).
    double positionErrorMax = 0;
    double positionErrorMean = 0;
    std::uint64_t interpolatedContributions = 0; // of contributions, positions interpolated
    // Of contributions, those whose correction gain (vignetting over the camera's rig gain)
    // exceeded u2.8's 1023/256 and were stored at it: under-corrected, darker than the rest.
    std::uint64_t clampedGains = 0;
    std::vector<std::uint8_t> overlap; // W x H, cameras seeing each pixel (recordOverlap)
};

inline constexpr int kInterpolationStep = 16;                  // output columns per segment
inline constexpr double kInterpolationTolerance = 1.0 / 128;    // source pixels, at the midpoint
inline constexpr double kBorderMargin = 1.0 / 32;               // source pixels
inline constexpr double kGainTolerance = 1.0 / 4096;            // vignetting gain, at the midpoint
// What positionErrorMax stays below: u12.4 rounding (sqrt(2) / 32) plus twice the tolerance.
inline constexpr double kMaxPositionError = 1.0 / 16;

// The largest LUT buildLut makes: W x H x K x 8 entry bytes at most this (1 GiB: an
// 8192x4096 panorama with K=4), checked before anything is allocated. The file format
// could hold up to 4 GiB, far beyond what the stitcher can read per frame.
inline constexpr std::uint64_t kMaxLutEntryBytes = 1ull << 30;

// W x H x K x 8, without overflow for any grid (W, H < 2^16, K <= 4).
constexpr std::uint64_t lutEntryBytes(int width, int height, int k)
{
    return std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(k) * 8u;
}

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
// Source positions: unless exactProjection, each row is cut into segments of
// kInterpolationStep columns; per camera, the exact projections at the
// segment nodes give a cubic (Lagrange, four nodes) in the column, checked
// against an exact projection at the segment's midpoint, where that cubic's
// error peaks. Segments whose check exceeds kInterpolationTolerance, whose
// nodes do not project, and positions within kBorderMargin of the sensor
// border (where the in-sensor decision could flip) are projected exactly.
// Camera selection (omega . t) and the Gaussian and nearest weights stay
// exact; feather weights use the position. The contribution gain
// (calib::Camera::correctionGain: the vignetting correction over the camera's
// photometric gain, clamped at the u2.8 maximum 1023/256) is interpolated
// alike (its midpoint check: kGainTolerance, 1/16 of its step).
// Deterministic: the bytes do not depend on the thread count. A grid whose entries
// would exceed kMaxLutEntryBytes is refused (Errc::invalid_argument) up front.
Result<BuildResult> buildLut(const calib::Rig& rig, const PanoramaGrid& grid,
                             const BuildOptions& options);

// The latitudes the rig sees: the lowest and the highest latitude (radians) of a
// direction that some camera images, that is inside its field-of-view cone
// (omega . t > cos(alpha / 2), as buildLut selects) and projecting inside its
// sensor (0 <= x <= w - 1, 0 <= y <= h - 1). Latitude has no extremum on the
// sphere but at the poles, so over what a camera images it peaks on that
// region's boundary: the image of the sensor border (unprojected every
// kBandBorderStep source pixels) and the cone's rim where it lands on the
// sensor (kBandRimSamples points), or at a pole the camera images. Each
// extreme is widened outward by the largest angle between neighbouring border
// samples (what lies between two samples) and clamped to [-pi/2, pi/2].
// Every direction some camera images lies in it (`--lat-range auto` starts
// from it, see autoLatitudes). Lenses whose radial mapping folds back over the
// cone are refused (the border would not bound what they image).
struct LatitudeBand {
    double min = 0; // radians
    double max = 0;
};
inline constexpr double kBandBorderStep = 0.5; // source pixels
inline constexpr int kBandRimSamples = 8192;
Result<LatitudeBand> coveredLatitudes(const calib::Rig& rig);

// `--lat-range auto` for a grid (equirect, cpd or cylinder; its type, width and height
// and longitudes are used): coveredLatitudes, then each edge whose first (last) row of
// that grid holds no pixel some camera images (the seen extreme is a sensor corner's
// tip, narrower there than a column) pulled inward a quarter of a row at a time until
// its row holds one, so the panorama has no all-black row. Refuses a band a cylinder
// cannot take (a pole seen) and a rig whose rows cannot all be covered.
Result<LatitudeBand> autoLatitudes(const calib::Rig& rig, const GridParams& grid);

} // namespace camhead::lut
