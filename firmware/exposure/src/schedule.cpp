// Exposure controller: per-camera, global and HDR-pair metering, plans that switch every camera on one frame.
#include "camhead/exposure/schedule.hpp"

#include <cstdio>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

namespace camhead::exposure {

namespace {

std::optional<double> number(std::string_view text)
{
    double v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
        return std::nullopt;
    return v;
}

} // namespace

Status parseAeMode(std::string_view text, ControllerConfig& config)
{
    if (text == "on") {
        config.ae = AeMode::on;
    } else if (text == "global") {
        config.ae = AeMode::global;
    } else if (text.starts_with("fixed:")) {
        const auto us = number(text.substr(6));
        if (!us || !(*us >= 1 && *us <= kMaxFixedExposureUs))
            return fail(Errc::invalid_argument, "--ae " + std::string(text) +
                                                    ": exposure must be microseconds in 1..10000000");
        config.ae = AeMode::fixed;
        config.fixedExposureUs = *us;
    } else {
        return fail(Errc::invalid_argument,
                    "--ae " + std::string(text) + ": expected on, global or fixed:US");
    }
    return ok();
}

Status parseHdrMode(std::string_view text, ControllerConfig& config)
{
    if (text == "off")
        config.hdr = HdrMode::off;
    else if (text == "pairs")
        config.hdr = HdrMode::pairs;
    else
        return fail(Errc::invalid_argument, "--hdr " + std::string(text) + ": expected off or pairs");
    return ok();
}

std::string hdrRatioName(const ControllerConfig& config)
{
    if (config.coverage)
        return "coverage";
    if (config.hdrRatio == 0)
        return "adaptive";
    char text[32];
    std::snprintf(text, sizeof text, "%g", config.hdrRatio);
    return text;
}

Status parseHdrRatio(std::string_view text, ControllerConfig& config)
{
    config.coverage = text == "coverage";
    if (config.coverage)
        return ok();
    if (text == "adaptive") {
        config.hdrRatio = 0;
        return ok();
    }
    const auto r = number(text);
    if (!r || *r < 1 || *r > 256)
        return fail(Errc::invalid_argument,
                    "--hdr-ratio " + std::string(text) + ": expected a ratio 1..256 (4, 8), adaptive or coverage");
    config.hdrRatio = *r;
    return ok();
}

namespace {

// Histogram bins as level spans (fraction of the range above black): the window is the
// bins strictly above black up to the top bin (exclusive); below and above it, masses.
struct Window {
    double lo = 0, hi = 0;   // levels of the window's edges
    double below = 0, above = 0; // fractions of the pixels
    struct Bin {
        double level0, level1, fraction; // in-window [level0, level1) and its fraction of the pixels
    };
    std::vector<Bin> bins;
};

Window window(const FrameStats& st)
{
    Window w;
    const double n = double(st.pixels());
    const double binCodes = double(1u << st.bits) / double(FrameStats::kBins);
    const double full = double((1u << st.bits) - 1 - st.black);
    auto level = [&](double code) { return (code - double(st.black)) / full; };
    for (std::size_t i = 0; i < FrameStats::kBins; ++i) {
        const double e0 = double(i) * binCodes, f = n > 0 ? st.histogram[i] / n : 0;
        if (i + 1 == FrameStats::kBins) {
            w.above += f;
            w.hi = level(e0);
        } else if (e0 <= double(st.black)) {
            w.below += f;
        } else {
            if (w.lo == 0)
                w.lo = level(e0);
            const double l0 = level(e0);
            w.bins.push_back({l0, std::max(std::min(level(e0 + binCodes), 1.0), l0), f});
        }
    }
    return w;
}

} // namespace

CoveragePlacement placeByCoverage(const FrameStats& shortStats, double shortTaken,
                                  const FrameStats& longStats, double longTaken,
                                  const ClassCoverage& pixels, const SensorLimits& limits,
                                  std::optional<double> pinnedLong)
{
    const Window ws = window(shortStats), wl = window(longStats);
    const double minTotal = std::max(limits.minExposureUs, 1e-3);
    const double maxTotal = std::max(limits.maxExposureUs * limits.maxAnalogGain * limits.maxDigitalGain, minTotal);
    CoveragePlacement out{shortTaken, longTaken, 1};
    if (ws.lo <= 0 || ws.hi <= ws.lo || !(shortTaken > 0) || !(longTaken > 0) || shortStats.pixels() == 0 ||
        longStats.pixels() == 0)
        return out;
    const double span = std::log2(ws.hi / ws.lo); // one window in stops
    // The log2 radiance axis (level per us) in eighth stops, wide enough for every candidate window.
    constexpr double kStep = 0.125;
    const double x0 = std::log2(ws.lo / maxTotal) - 2 * span - 1;
    const double x1 = std::log2(ws.hi / minTotal) + 2 * span + 1;
    const std::size_t n = std::size_t(std::ceil((x1 - x0) / kStep));
    auto cell = [&](double x) { return (x - x0) / kStep; };
    // Adds `mass` spread uniformly over [xa, xb) to `d`.
    auto spread = [&](std::vector<double>& d, double xa, double xb, double mass) {
        const double ca = std::clamp(cell(xa), 0.0, double(n)), cb = std::clamp(cell(xb), 0.0, double(n));
        if (mass <= 0)
            return;
        if (cb - ca < 1e-9) {
            d[std::min(std::size_t(ca), n - 1)] += mass;
            return;
        }
        for (std::size_t i = std::size_t(ca); i < n && double(i) < cb; ++i)
            d[i] += mass * (std::min(double(i + 1), cb) - std::max(double(i), ca)) / (cb - ca);
    };
    struct Class {
        const Window* w;
        double a, b; // window edges on the axis
        std::vector<double> density;
    };
    auto make = [&](const Window& w, double taken) {
        Class c{&w, std::log2(w.lo / taken), std::log2(w.hi / taken), std::vector<double>(n)};
        return c;
    };
    Class cs = make(ws, shortTaken), cl = make(wl, longTaken);
    auto fill = [&](Class& c, double taken) {
        for (const auto& bin : c.w->bins)
            spread(c.density, std::log2(bin.level0 / taken), std::log2(bin.level1 / taken), bin.fraction);
    };
    fill(cs, shortTaken);
    fill(cl, longTaken);
    std::vector<double> pooled(n);
    std::vector<bool> seen(n); // a window saw a pixel there (not what the priors spread)
    for (std::size_t i = 0; i < n; ++i) {
        const double x = x0 + (double(i) + 0.5) * kStep;
        const bool inS = x >= cs.a && x < cs.b, inL = x >= cl.a && x < cl.b;
        pooled[i] = inS && inL ? (cs.density[i] + cl.density[i]) / 2 : inS ? cs.density[i] : inL ? cl.density[i] : 0;
        seen[i] = pooled[i] > 0;
    }
    // What no window saw: below the lowest window, above the highest, between disjoint ones.
    const Class& low = cl.a <= cs.a ? cl : cs;
    const Class& high = cl.a <= cs.a ? cs : cl;
    // How far the mass beyond an outer window reaches: as far as it would at the density the
    // window saw in its stop next to that edge (the histogram's bottom bin is one stop wide,
    // so a stop is the finest span both edges resolve), at least one cell and at most one
    // window's span (the furthest one exposure step can reveal); a window that saw nothing
    // next to the edge says nothing about the slope: one span.
    auto edgeMass = [&](double xa, double xb) {
        double m = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double x = x0 + (double(i) + 0.5) * kStep;
            m += x >= xa && x < xb ? pooled[i] : 0;
        }
        return m;
    };
    auto extent = [&](double mass, double perStop) {
        return perStop > 0 ? std::clamp(mass / perStop, kStep, span) : span;
    };
    const double belowExtent = extent(low.w->below, edgeMass(low.a, low.a + 1));
    const double aboveExtent = extent(high.w->above, edgeMass(high.b - 1, high.b));
    spread(pooled, low.a - belowExtent, low.a, low.w->below);
    spread(pooled, high.b, high.b + aboveExtent, high.w->above);
    // The highlights the shortest exposure saturates are scene range as surely as what a window
    // saw: they count as occupied over their extent, so a pair that reveals them gains range
    // (counting only what windows saw held the short class above saturated windows: a pair
    // moving towards them lost seen shadow range and gained nothing). Not so below the lowest
    // window: under the noise floor radiance has no bottom, the extent there is no range.
    std::vector<bool> saturatedRange(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double x = x0 + (double(i) + 0.5) * kStep;
        saturatedRange[i] = x >= high.b && x < high.b + aboveExtent;
    }
    if (high.a > low.b)
        spread(pooled, low.b, high.a, std::max(0.0, low.w->above + high.w->below - 1));
    double sum = 0;
    for (double v : pooled)
        sum += v;
    if (!(sum > 0))
        return out;
    // Occupied cells: a window saw at least one pixel's worth of mass there, or the highest
    // window's saturated mass reaches there (the range the scene is known to span; what lies
    // below the lowest window or in a gap counts in pixels only).
    const double onePixel = 1.0 / double(shortStats.pixels() + longStats.pixels());
    std::vector<double> cum(n + 1), occupied(n + 1);
    std::size_t first = n, last = 0;
    for (std::size_t i = 0; i < n; ++i) {
        cum[i + 1] = cum[i] + pooled[i] / sum;
        occupied[i + 1] = occupied[i] + ((seen[i] || saturatedRange[i]) && pooled[i] / sum >= onePixel ? 1 : 0);
        if (pooled[i] > 0) {
            first = std::min(first, i);
            last = i;
        }
    }
    const double xFirst = x0 + double(first) * kStep, xLast = x0 + double(last + 1) * kStep;
    auto at = [&](const std::vector<double>& prefix, double x) {
        const double c = std::clamp(cell(x), 0.0, double(n));
        const std::size_t i = std::min(std::size_t(c), n - 1);
        return prefix[i] + (prefix[i + 1] - prefix[i]) * (c - double(i));
    };
    auto F = [&](double x) { return at(cum, x); };
    auto O = [&](double x) { return at(occupied, x) / std::max(occupied[n], 1.0); };
    double fl = double(pixels.longOnly), fs = double(pixels.shortOnly), fb = double(pixels.both);
    if (fl + fs + fb <= 0)
        fb = 1;
    const double fsum = fl + fs + fb;
    fl /= fsum, fs /= fsum, fb /= fsum;
    const double loLog = std::log2(ws.lo), hiLog = std::log2(ws.hi);
    const double tolerance = onePixel;
    struct Candidate {
        double ts, tl, bad, margin;
    };
    std::vector<Candidate> all;
    // Scores the pair (short 2^s us, long 2^(s + r) us).
    auto consider = [&](double s, double r) {
        const double aS = loLog - s, bS = hiLog - s, aL = aS - r, bL = bS - r;
        const double clipS = F(aS) + 1 - F(bS), clipL = F(aL) + 1 - F(bL);
        const double both = F(aL) + 1 - F(bS) + std::max(0.0, F(aS) - F(bL));
        // The stops of the scene no exposure of the pair captures (the panorama's range).
        const double range = O(aL) + 1 - O(bS) + std::max(0.0, O(aS) - O(bL));
        all.push_back({std::exp2(s), std::exp2(s + r), fl * clipL + fs * clipS + fb * both + range,
                       std::min(xFirst - aL, bS - xLast)});
    };
    const double sMin = std::log2(minTotal), sMax = std::log2(maxTotal);
    if (pinnedLong) {
        // The long class stays where it is pinned; the short class takes the quarter stops below it.
        const double l = std::log2(std::clamp(*pinnedLong, minTotal, maxTotal));
        for (double r = 0; r <= 8 + 1e-9 && l - r >= sMin - 1e-9; r += 0.25)
            consider(l - r, r);
    } else {
        for (double s = sMin; s <= sMax + 1e-9; s += 0.25)
            for (double r = 0; r <= 8 + 1e-9 && s + r <= sMax + 1e-9; r += 0.25)
                consider(s, r);
    }
    double best = 2;
    for (const auto& c : all)
        best = std::min(best, c.bad);
    const Candidate* pick = nullptr;
    for (const auto& c : all)
        if (c.bad <= best + tolerance && (!pick || c.margin > pick->margin))
            pick = &c;
    return pick ? CoveragePlacement{pick->ts, pick->tl, pick->bad} : out;
}

Result<ExposureController> ExposureController::create(const ControllerConfig& config, int cameras,
                                                      std::vector<ExposureClass> classes)
{
    if (auto s = validate(config.params); !s)
        return fail(s.error());
    if (cameras < 1 || cameras > 63)
        return fail(Errc::invalid_argument, "exposure: " + std::to_string(cameras) + " cameras (1..63)");
    if (config.latencyFrames < 0 || config.latencyFrames > 16)
        return fail(Errc::invalid_argument, "exposure: latency of " +
                                                std::to_string(config.latencyFrames) + " frames (0..16)");
    if (config.hdr == HdrMode::pairs) {
        if (classes.size() != std::size_t(cameras))
            return fail(Errc::invalid_argument,
                        "exposure: HDR pairs need one exposure class per camera, got " +
                            std::to_string(classes.size()) + " for " + std::to_string(cameras));
        if (config.hdrRatio != 0 && config.hdrRatio < 1)
            return fail(Errc::invalid_argument, "exposure: HDR ratio " +
                                                    std::to_string(config.hdrRatio) + " below 1");
        if (!(config.shortHighlightPercentile > 0 && config.shortHighlightPercentile <= 1))
            return fail(Errc::invalid_argument, "exposure: short-class highlight percentile " +
                                                    std::to_string(config.shortHighlightPercentile) +
                                                    " is not in (0, 1]");
        if (!(config.shortHighlightMaxStops >= 0))
            return fail(Errc::invalid_argument, "exposure: short-class highlight limit of " +
                                                    std::to_string(config.shortHighlightMaxStops) +
                                                    " stops is negative");
        if (config.hdrRatio == 0 && !(config.shadowPercentile > 0 && config.shadowPercentile < 1 &&
                                      config.shadowLevel > 0 && config.shadowLevel < 1))
            return fail(Errc::invalid_argument, "exposure: adaptive HDR shadow percentile " +
                                                    std::to_string(config.shadowPercentile) + " / level " +
                                                    std::to_string(config.shadowLevel) + " not in (0, 1)");
        if (config.hdrRatio == 0 && config.maxAdaptiveRatio < 2)
            return fail(Errc::invalid_argument, "exposure: adaptive HDR ratio maximum " +
                                                    std::to_string(config.maxAdaptiveRatio) + " below 2");
    } else {
        classes.assign(std::size_t(cameras), ExposureClass::long_);
    }
    return ExposureController(config, cameras, std::move(classes));
}

ExposureController::ExposureController(const ControllerConfig& config, int cameras,
                                       std::vector<ExposureClass> classes)
    : config_(config), cameras_(cameras), classes_(std::move(classes))
{
    const SensorLimits& lim = config_.params.limits;
    const double startUs = config_.ae == AeMode::fixed ? config_.fixedExposureUs
                                                       : std::min(10000.0, lim.maxExposureUs);
    const ExposureSetting start = splitExposure(startUs, lim, config_.params.flicker);
    const int loops = config_.ae == AeMode::on && config_.hdr == HdrMode::off ? cameras : 1;
    // HDR pairs: one loop meters the short class like global exposure (mean
    // target under the highlight bound); the long class follows at the ratio.
    if (config_.hdr == HdrMode::pairs)
        ratio_ = config_.hdrRatio == 0 ? 4 : config_.hdrRatio;
    for (int i = 0; i < loops; ++i)
        loops_.emplace_back(config_.params, start);
    const ExposureSetting longStart = splitExposure(start.total() * ratio_, lim, config_.params.flicker);
    ExposurePlan first;
    for (int c = 0; c < cameras_; ++c) {
        const ExposureClass cls = classes_[std::size_t(c)];
        first.cameras.push_back(
            {cls == ExposureClass::short_ || config_.hdr == HdrMode::off ? start : longStart, cls});
    }
    history_.push_back(std::move(first));
}

const std::vector<CameraExposure>& ExposureController::inEffect(std::uint64_t frame) const
{
    for (auto it = history_.rbegin(); it != history_.rend(); ++it)
        if (it->applyFrame <= frame)
            return it->cameras;
    return history_.front().cameras;
}

std::vector<CameraExposure> ExposureController::plan(std::uint64_t frame,
                                                     std::span<const FrameStats> stats,
                                                     Status& status)
{
    const auto& taken = inEffect(frame);
    const AeParams& p = config_.params;
    std::vector<CameraExposure> next = history_.back().cameras;
    if (config_.ae == AeMode::fixed && config_.hdr == HdrMode::off)
        return next;
    if (config_.hdr == HdrMode::off && config_.ae == AeMode::on) {
        for (int c = 0; c < cameras_; ++c)
            if (stats[std::size_t(c)].pixels() > 0) // cameras without statistics keep their exposure
                next[std::size_t(c)].setting =
                    loops_[std::size_t(c)].update(stats[std::size_t(c)], taken[std::size_t(c)].setting);
        return next;
    }
    // One exposure per class: meter the union of the class's cameras. Every
    // camera of a class was taken with the same setting (plans switch all).
    auto classStats = [&](ExposureClass cls, ExposureSetting& classTaken) -> std::optional<FrameStats> {
        std::vector<FrameStats> members;
        for (int c = 0; c < cameras_; ++c)
            if (classes_[std::size_t(c)] == cls && stats[std::size_t(c)].pixels() > 0) {
                members.push_back(stats[std::size_t(c)]);
                classTaken = taken[std::size_t(c)].setting;
            }
        if (members.empty())
            return std::nullopt;
        auto sum = combineStats(members);
        if (!sum) {
            status = fail(sum.error());
            return std::nullopt;
        }
        return *sum;
    };
    if (config_.hdr == HdrMode::off) {
        ExposureSetting taken0;
        const auto all = classStats(ExposureClass::long_, taken0);
        if (status && all) {
            const ExposureSetting setting = loops_.front().update(*all, taken0);
            for (auto& cam : next)
                cam.setting = setting;
        }
        return next;
    }
    ExposureSetting longTaken, shortTaken;
    const auto shortStats = classStats(ExposureClass::short_, shortTaken);
    const auto longStats = status ? classStats(ExposureClass::long_, longTaken) : std::nullopt;
    if (!status)
        return next;
    double shortTotal = 0;
    for (std::size_t c = 0; c < next.size(); ++c)
        if (classes_[c] == ExposureClass::short_)
            shortTotal = next[c].setting.total();
    if (config_.coverage) {
        if (!shortStats || !longStats)
            return next; // a class without statistics: hold
        double longTotal = shortTotal * ratio_;
        for (std::size_t c = 0; c < next.size(); ++c)
            if (classes_[c] == ExposureClass::long_)
                longTotal = next[c].setting.total();
        // --ae fixed:US pins the long class there (as with a fixed ratio); only the short one moves.
        const bool pinned = config_.ae == AeMode::fixed;
        const CoveragePlacement place =
            placeByCoverage(*shortStats, shortTaken.total(), *longStats, longTaken.total(), config_.classPixels,
                            p.limits, pinned ? std::optional<double>(config_.fixedExposureUs) : std::nullopt);
        const bool fast = frames_ < p.fastStartFrames;
        shortTotal = dampedTotal(shortTotal, place.shortTotal, p.damping, p.fastStartStops, fast, p.deadbandStops);
        longTotal = pinned ? config_.fixedExposureUs
                           : dampedTotal(longTotal, place.longTotal, p.damping, p.fastStartStops, fast,
                                         p.deadbandStops);
        const ExposureSetting longSetting = splitExposure(std::max(longTotal, shortTotal), p.limits, p.flicker);
        const ExposureSetting shortSetting = splitExposure(shortTotal, p.limits, p.flicker);
        ratio_ = longSetting.total() / shortSetting.total();
        for (std::size_t c = 0; c < next.size(); ++c)
            next[c].setting = classes_[c] == ExposureClass::long_ ? longSetting : shortSetting;
        return next;
    }
    if (config_.ae == AeMode::fixed) {
        shortTotal = config_.fixedExposureUs / ratio_;
    } else if (shortStats) {
        // The pair brackets what one exposure would meter: the short class
        // aims half the ratio's stops below the mean target, the long class
        // sits the other half above (an adaptive ratio follows the shadows
        // from the long class, so there the short class sits a fixed stop
        // under: no loop between the two). The short class holds the
        // highlights for the whole head: its cameras are only part of it, so
        // it keeps a higher percentile (shortHighlightPercentile) under the
        // bound than one exposure does, else the highlights the long cameras
        // see beside them clip in both. Light sources no bracket can hold
        // would drive that towards zero and sink the long class's shadows:
        // the short class goes at most shortHighlightMaxStops under what the
        // usual percentile asks.
        const double below = config_.hdrRatio > 0 ? std::sqrt(ratio_) : 2.0;
        const SensorLimits& lim = p.limits;
        const double maxTotal = lim.maxExposureUs * lim.maxAnalogGain * lim.maxDigitalGain;
        const double strict = AutoExposure::idealTotal(*shortStats, shortTaken.total(), p.targetMean / below,
                                                       config_.shortHighlightPercentile, p.highlightBound,
                                                       p.saturatedStep);
        const double usual = AutoExposure::idealTotal(*shortStats, shortTaken.total(), p.targetMean / below,
                                                      p.highlightPercentile, p.highlightBound, p.saturatedStep);
        const double ideal = std::clamp(std::max(strict, usual / std::exp2(config_.shortHighlightMaxStops)),
                                        lim.minExposureUs, maxTotal);
        shortTotal = dampedTotal(shortTotal, ideal, p.damping, p.fastStartStops,
                                 frames_ < p.fastStartFrames, p.deadbandStops);
    }
    if (config_.hdrRatio == 0 && longStats) {
        // Adaptive: the long class lifts its shadow percentile to the shadow
        // level; the ratio follows in half-stop steps within [2, max].
        const double shadow = longStats->percentileLevel(config_.shadowPercentile);
        const double ideal = shadow > 1e-6 ? longTaken.total() * config_.shadowLevel / shadow
                                           : longTaken.total() * 4;
        const double wanted = std::clamp(ideal / std::max(shortTotal, 1e-9), 2.0, config_.maxAdaptiveRatio);
        const double stops = std::log2(dampedTotal(ratio_, wanted, p.damping, p.fastStartStops,
                                                   frames_ < p.fastStartFrames, 0.0));
        ratio_ = std::clamp(std::exp2(std::round(2 * stops) / 2), 2.0, config_.maxAdaptiveRatio);
    }
    const ExposureSetting longSetting = splitExposure(shortTotal * ratio_, p.limits, p.flicker);
    const ExposureSetting shortSetting = splitExposure(shortTotal, p.limits, p.flicker);
    ratio_ = longSetting.total() / shortSetting.total(); // after the limits
    for (std::size_t c = 0; c < next.size(); ++c)
        next[c].setting = classes_[c] == ExposureClass::long_ ? longSetting : shortSetting;
    return next;
}

Result<std::optional<ExposurePlan>> ExposureController::onFrame(std::uint64_t frame,
                                                                std::span<const FrameStats> stats)
{
    if (stats.size() != std::size_t(cameras_))
        return fail(Errc::invalid_argument, "exposure: statistics of " + std::to_string(stats.size()) +
                                                " cameras for a controller of " +
                                                std::to_string(cameras_));
    for (std::size_t c = 0; c < stats.size(); ++c)
        if (stats[c].frame != frame)
            return fail(Errc::invalid_argument, "exposure: camera " + std::to_string(c) +
                                                    " statistics are of frame " +
                                                    std::to_string(stats[c].frame) + ", not " +
                                                    std::to_string(frame));
    Status status = ok();
    std::vector<CameraExposure> next = plan(frame, stats, status);
    ++frames_;
    if (!status)
        return fail(status.error());
    // Keep the plans a frame still in the sensors' pipeline may refer to.
    while (history_.size() > 1 && history_[1].applyFrame + std::uint64_t(config_.latencyFrames) + 2 <= frame)
        history_.pop_front();
    if (next == history_.back().cameras)
        return std::optional<ExposurePlan>{};
    ExposurePlan p{frame + std::uint64_t(config_.latencyFrames), std::move(next)};
    // A later plan replaces one not yet applied for the same frame.
    if (history_.size() > 1 && history_.back().applyFrame >= p.applyFrame)
        history_.back() = p;
    else
        history_.push_back(p);
    return std::optional<ExposurePlan>(std::move(p));
}

} // namespace camhead::exposure
