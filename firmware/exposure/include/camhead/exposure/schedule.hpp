// Exposure control of the whole head: modes on/global/fixed, HDR long/short pairs, frame-synchronous plans.
#pragma once

#include "camhead/exposure/auto_exposure.hpp"
#include "camhead/exposure/hdr_classes.hpp"

#include <deque>
#include <optional>
#include <string_view>
#include <vector>

namespace camhead::exposure {

enum class AeMode : std::uint8_t { on, global, fixed };
enum class HdrMode : std::uint8_t { off, pairs };

struct ControllerConfig {
    AeMode ae = AeMode::on;
    double fixedExposureUs = 10000; // AeMode::fixed
    HdrMode hdr = HdrMode::off;
    double hdrRatio = 4;          // long / short total exposure; 0: adaptive
    double maxAdaptiveRatio = 32; // adaptive ratio range [2, max]
    // Adaptive ratio: the long class lifts this percentile of its pixels to
    // this level (the noise floor of the statistics is at ~0.017), so the
    // darkest percent of the scene is captured above it.
    double shadowPercentile = 0.01;
    double shadowLevel = 0.1;
    // HDR pairs: the short class keeps this percentile of its pixels under
    // params.highlightBound (one exposure keeps params.highlightPercentile),
    // but goes at most this many stops under what that usual percentile asks.
    double shortHighlightPercentile = 0.999;
    double shortHighlightMaxStops = 1.5;
    // --hdr-ratio coverage: both classes' exposures (and so the ratio) placed by
    // placeByCoverage from the two classes' histograms each frame (under AeMode::fixed
    // the long class stays at fixedExposureUs and the short one is placed); hdrRatio, the
    // adaptive shadow fields and the short-class highlight fields are not used.
    bool coverage = false;
    // Output pixels seen by the long class only, the short only and both (from the
    // LUT: classCoverage); coverage placement weighs its predicted clipping by them.
    // All zero: every pixel counts as seen by both.
    ClassCoverage classPixels;
    int latencyFrames = 2;        // plans made after frame N apply from frame N + latency
    AeParams params;
};

// Exposure placement that maximises correctly exposed coverage. The two classes'
// histograms, each taken at its class's total exposure, are pooled into one
// distribution of radiance (per unit exposure, on a log2 axis): where both classes'
// windows (the codes between the bin above black and the top bin) see a radiance
// the two densities are averaged, where one does its density is used, and the mass a
// class reports beyond every window (below the long window, above the short one) is
// spread over the stops it would fill at the density the window saw in its stop next to
// that edge (at least an eighth stop, at most one window's span: the furthest one exposure
// step can reveal; one span where the window saw nothing there); the mass in a gap between
// disjoint windows over the gap. Every candidate pair
// (short, long) on a quarter-stop grid within the sensor's limits (ratio 1..256) is
// scored by the predicted fraction of output pixels not correctly exposed (long-only
// pixels outside the long window, short-only outside the short window, pixels of both
// outside the union) plus the fraction of the occupied radiance range (at least one pixel
// per eighth stop, seen by a window or within the extent of the short window's saturated
// mass) that the pair's windows do not hold. Among the candidates within one pixel of the best (one part in
// the statistics' pixel count), the one with the widest margin between the pooled
// distribution's extremes and the union's edges is taken. No scene constants: the
// window comes from the histogram's bins, the search range from the limits.
struct CoveragePlacement {
    double shortTotal = 0, longTotal = 0; // us at unit gain
    double predictedBad = 0;              // fraction of output pixels not correctly exposed
};
// With `pinnedLong` (us; --ae fixed:US) only pairs whose long exposure is that one are
// candidates: the short class is placed below the pinned long class.
CoveragePlacement placeByCoverage(const FrameStats& shortStats, double shortTaken,
                                  const FrameStats& longStats, double longTaken,
                                  const ClassCoverage& pixels, const SensorLimits& limits,
                                  std::optional<double> pinnedLong = std::nullopt);

// The longest exposure --ae fixed:US takes (10 s), for every controller that parses it.
inline constexpr double kMaxFixedExposureUs = 10'000'000;

// The --hdr-ratio of a config as written: "coverage", "adaptive" or the ratio ("4").
std::string hdrRatioName(const ControllerConfig& config);

// "on", "global", "fixed:US" / "off", "pairs" / "4", "8", "adaptive", "coverage"; errors name the value.
Status parseAeMode(std::string_view text, ControllerConfig& config);
Status parseHdrMode(std::string_view text, ControllerConfig& config);
Status parseHdrRatio(std::string_view text, ControllerConfig& config);

struct CameraExposure {
    ExposureSetting setting;
    ExposureClass cls = ExposureClass::long_;
    bool operator==(const CameraExposure&) const = default;
};

// New exposures for every camera, all switching on frame `applyFrame`.
struct ExposurePlan {
    std::uint64_t applyFrame = 0;
    std::vector<CameraExposure> cameras;
};

class ExposureController {
public:
    // `classes` is required for HdrMode::pairs (one class per camera).
    static Result<ExposureController> create(const ControllerConfig& config, int cameras,
                                             std::vector<ExposureClass> classes = {});

    // The plan in effect from frame 0 (what to program before streaming).
    const ExposurePlan& initial() const { return history_.front(); }

    // Statistics of frame `frame` from every camera (camera order); returns a
    // plan when any exposure changes. The statistics are attributed to the
    // exposures in effect on `frame`.
    Result<std::optional<ExposurePlan>> onFrame(std::uint64_t frame,
                                                std::span<const FrameStats> stats);

    // Exposures in effect on `frame` (the last plan applied at or before it).
    const std::vector<CameraExposure>& inEffect(std::uint64_t frame) const;
    // Long / short total exposure ratio currently planned (1 without HDR).
    double ratio() const { return ratio_; }
    const ControllerConfig& config() const { return config_; }
    int cameras() const { return cameras_; }

private:
    ExposureController(const ControllerConfig& config, int cameras,
                       std::vector<ExposureClass> classes);
    std::vector<CameraExposure> plan(std::uint64_t frame, std::span<const FrameStats> stats,
                                     Status& status);

    ControllerConfig config_;
    int cameras_ = 0;
    std::vector<ExposureClass> classes_;
    std::vector<AutoExposure> loops_; // per camera (on), one (global, HDR short class)
    double ratio_ = 1;
    int frames_ = 0;
    std::deque<ExposurePlan> history_;
};

} // namespace camhead::exposure
