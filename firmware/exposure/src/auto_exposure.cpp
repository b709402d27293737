// Auto-exposure: metering from the receiver histogram, exposure-first split, damped log-domain loop.
#include "camhead/exposure/auto_exposure.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace camhead::exposure {

std::uint64_t FrameStats::pixels() const
{
    std::uint64_t n = 0;
    for (auto count : histogram)
        n += count;
    return n;
}

namespace {

double fullScale(const FrameStats& s)
{
    return double((1u << s.bits) - 1u) - double(s.black);
}

double codeToLevel(const FrameStats& s, double code)
{
    return std::clamp((code - double(s.black)) / fullScale(s), 0.0, 1.0);
}

} // namespace

double FrameStats::meanLevel() const { return codeToLevel(*this, mean); }

double FrameStats::percentileLevel(double fraction) const
{
    const std::uint64_t n = pixels();
    if (n == 0)
        return 0;
    const double binCodes = double(1u << bits) / double(kBins);
    const double wanted = std::clamp(fraction, 0.0, 1.0) * double(n);
    double below = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
        const double count = histogram[i];
        if (count > 0 && below + count >= wanted) {
            const double inside = (wanted - below) / count;
            return codeToLevel(*this, (double(i) + inside) * binCodes);
        }
        below += count;
    }
    return 1;
}

double FrameStats::topBinFraction() const
{
    const std::uint64_t n = pixels();
    return n == 0 ? 0 : double(histogram[kBins - 1]) / double(n);
}

Result<FrameStats> combineStats(std::span<const FrameStats> stats)
{
    if (stats.empty())
        return fail(Errc::invalid_argument, "exposure: no camera statistics to combine");
    FrameStats sum;
    sum.frame = stats[0].frame;
    sum.bits = stats[0].bits;
    sum.black = stats[0].black;
    double weightedMean = 0;
    std::uint64_t pixels = 0;
    for (std::size_t c = 0; c < stats.size(); ++c) {
        const FrameStats& s = stats[c];
        if (s.bits != sum.bits || s.black != sum.black)
            return fail(Errc::invalid_argument,
                        "exposure: camera " + std::to_string(c) + " statistics are " +
                            std::to_string(s.bits) + "-bit black " + std::to_string(s.black) +
                            ", camera 0's are " + std::to_string(sum.bits) + "-bit black " +
                            std::to_string(sum.black));
        const std::uint64_t n = s.pixels();
        for (std::size_t i = 0; i < FrameStats::kBins; ++i)
            sum.histogram[i] += s.histogram[i];
        weightedMean += s.mean * double(n);
        pixels += n;
        sum.clipHigh += s.clipHigh;
        sum.clipLow += s.clipLow;
    }
    sum.mean = pixels ? weightedMean / double(pixels) : 0;
    return sum;
}

ExposureSetting splitExposure(double totalUs, const SensorLimits& limits, Flicker flicker)
{
    const double maxTotal = limits.maxExposureUs * std::max(limits.maxAnalogGain, 1.0) *
                            std::max(limits.maxDigitalGain, 1.0);
    const double total = std::clamp(totalUs, limits.minExposureUs, maxTotal);
    double exposure = std::min(total, limits.maxExposureUs);
    bool quantized = false;
    if (flicker != Flicker::off) {
        // Light from mains flickers at twice the line frequency.
        const double period = 1e6 / (2.0 * double(static_cast<int>(flicker)));
        if (exposure >= period) {
            exposure = std::floor(exposure / period + 1e-9) * period;
            quantized = true;
        }
    }
    if (!quantized && limits.lineTimeUs > 0)
        exposure = std::min(std::max(std::round(exposure / limits.lineTimeUs), 1.0) * limits.lineTimeUs,
                            std::floor(limits.maxExposureUs / limits.lineTimeUs) * limits.lineTimeUs);
    exposure = std::max(exposure, limits.minExposureUs);
    ExposureSetting s;
    s.exposureUs = exposure;
    const double gain = total / exposure;
    s.analogGain = std::clamp(gain, 1.0, std::max(limits.maxAnalogGain, 1.0));
    s.digitalGain = std::clamp(gain / s.analogGain, 1.0, std::max(limits.maxDigitalGain, 1.0));
    return s;
}

Status validate(const AeParams& p)
{
    auto bad = [](const char* field, const std::string& why) {
        return fail(Errc::invalid_argument, std::string("exposure: ") + field + " " + why);
    };
    if (!(p.targetMean > 0 && p.targetMean < 1))
        return bad("target_mean", std::to_string(p.targetMean) + " is not in (0, 1)");
    if (!(p.highlightPercentile > 0 && p.highlightPercentile <= 1))
        return bad("highlight_percentile", std::to_string(p.highlightPercentile) + " is not in (0, 1]");
    if (!(p.highlightBound > p.targetMean && p.highlightBound <= 1))
        return bad("highlight_bound", std::to_string(p.highlightBound) + " is not in (target_mean, 1]");
    if (!(p.damping > 0 && p.damping <= 1))
        return bad("damping", std::to_string(p.damping) + " is not in (0, 1]");
    if (!(p.saturatedStep > 0 && p.saturatedStep < 1))
        return bad("saturated_step", std::to_string(p.saturatedStep) + " is not in (0, 1)");
    if (!(p.limits.minExposureUs > 0 && p.limits.minExposureUs <= p.limits.maxExposureUs))
        return bad("limits", "exposure range " + std::to_string(p.limits.minExposureUs) + ".." +
                                 std::to_string(p.limits.maxExposureUs) + " us is empty");
    if (p.limits.maxAnalogGain < 1 || p.limits.maxDigitalGain < 1)
        return bad("limits", "maximum gains must be at least 1");
    return ok();
}

double AutoExposure::idealTotal(const FrameStats& stats, double takenTotal, double targetMean,
                                double highlightPercentile, double highlightBound,
                                double saturatedStep)
{
    // A black frame carries no level: open up by the largest step the
    // saturated case allows in the other direction.
    const double level = stats.meanLevel();
    double ideal = level > 1e-6 ? takenTotal * targetMean / level : takenTotal / saturatedStep;
    const double highlight = stats.percentileLevel(highlightPercentile);
    if (highlightBound < 1 && highlight > 1e-6)
        ideal = std::min(ideal, takenTotal * highlightBound / highlight);
    // Saturated highlights only say "too bright by at least this much".
    if (saturatedStep < 1 && stats.topBinFraction() > 1 - highlightPercentile)
        ideal = std::min(ideal, takenTotal * saturatedStep);
    return ideal;
}

double dampedTotal(double from, double to, double damping, double fastStops, bool fast,
                   double deadbandStops)
{
    const double error = std::log2(to / from);
    if (std::abs(error) < deadbandStops)
        return from;
    const double step = fast || std::abs(error) > fastStops ? error : damping * error;
    return from * std::exp2(step);
}

AutoExposure::AutoExposure(const AeParams& params, ExposureSetting start)
    : params_(params), current_(start), ideal_(start.total())
{
}

void AutoExposure::reset(ExposureSetting start)
{
    current_ = start;
    ideal_ = start.total();
    frames_ = 0;
}

ExposureSetting AutoExposure::update(const FrameStats& stats, const ExposureSetting& taken)
{
    const SensorLimits& lim = params_.limits;
    const double maxTotal = lim.maxExposureUs * lim.maxAnalogGain * lim.maxDigitalGain;
    ideal_ = std::clamp(idealTotal(stats, taken.total(), params_.targetMean,
                                   params_.highlightPercentile, params_.highlightBound,
                                   params_.saturatedStep),
                        lim.minExposureUs, maxTotal);
    const bool fast = frames_ < params_.fastStartFrames;
    const double total = dampedTotal(current_.total(), ideal_, params_.damping,
                                     params_.fastStartStops, fast, params_.deadbandStops);
    ++frames_;
    if (total != current_.total())
        current_ = splitExposure(total, lim, params_.flicker);
    return current_;
}

} // namespace camhead::exposure
