// Auto-exposure: metering, exposure-first split with flicker and limits, convergence after a 5-stop step.
#include "camhead/exposure/auto_exposure.hpp"
#include "sim_sensor.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <deque>

using namespace camhead;
using namespace camhead::exposure;

TEST_CASE("exposure split: exposure first, then analog, then digital gain", "[exposure]")
{
    SensorLimits lim;
    lim.maxExposureUs = 30000;
    lim.maxAnalogGain = 8;
    lim.maxDigitalGain = 4;
    auto s = splitExposure(20000, lim, Flicker::off);
    CHECK(s.exposureUs == Approx(20000));
    CHECK(s.analogGain == 1);
    s = splitExposure(120000, lim, Flicker::off);
    CHECK(s.exposureUs == Approx(30000));
    CHECK(s.analogGain == Approx(4));
    CHECK(s.digitalGain == 1);
    s = splitExposure(30000 * 16, lim, Flicker::off);
    CHECK(s.analogGain == Approx(8));
    CHECK(s.digitalGain == Approx(2));
    s = splitExposure(1e9, lim, Flicker::off); // clamped at the limits
    CHECK(s.total() == Approx(30000 * 32));
    s = splitExposure(1, lim, Flicker::off);
    CHECK(s.exposureUs == Approx(lim.minExposureUs));
}

TEST_CASE("exposure split: flicker quantization and line time", "[exposure]")
{
    SensorLimits lim;
    lim.maxExposureUs = 33000;
    auto s = splitExposure(25000, lim, Flicker::hz50);
    CHECK(s.exposureUs == Approx(20000)); // two 100 Hz periods
    CHECK(s.total() == Approx(25000));
    s = splitExposure(25000, lim, Flicker::hz60);
    CHECK(s.exposureUs == Approx(1e6 / 120 * 3));
    CHECK(s.total() == Approx(25000));
    s = splitExposure(4000, lim, Flicker::hz50); // shorter than a period: untouched
    CHECK(s.exposureUs == Approx(4000));
    lim.lineTimeUs = 18.9;
    s = splitExposure(1000, lim, Flicker::off);
    CHECK(std::fmod(s.exposureUs, 18.9) == Approx(0).margin(1e-6));
}

TEST_CASE("metering: mean level, percentiles, combined statistics", "[exposure]")
{
    const auto scene = test::logNormalScene(4096, 1.0, 1.0);
    const auto st = test::frameStats(scene, 1.0, 0.18, 3);
    CHECK(st.pixels() == 4096);
    CHECK(st.meanLevel() > 0.15);
    CHECK(st.meanLevel() < 0.35);
    CHECK(st.percentileLevel(0.5) == Approx(0.18).epsilon(0.1));
    CHECK(st.percentileLevel(0.99) > st.percentileLevel(0.5));
    const std::vector<FrameStats> two{st, test::frameStats(scene, 1.0, 0.09, 3)};
    auto sum = combineStats(two);
    REQUIRE(sum);
    CHECK(sum->pixels() == 8192);
    CHECK(sum->mean == Approx((two[0].mean + two[1].mean) / 2));
    std::vector<FrameStats> mixed = two;
    mixed[1].bits = 12;
    auto bad = combineStats(mixed);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("camera 1") != std::string::npos);
    AeParams p;
    p.damping = 0;
    auto v = validate(p);
    REQUIRE_FALSE(v);
    CHECK(v.error().message().find("damping") != std::string::npos);
}

namespace {

struct StepRun {
    std::vector<double> level; // mean level per frame
    int settleFrames = -1;     // frames after the step until within 5% for good
    double overshoot = 0;      // largest excursion past the target, fraction
    int crossings = 0;         // sign changes of the error beyond the 5% band
};

// Scene steps by `stepStops` at frame 40; the sensor applies a request made
// after frame n from frame n + latency.
StepRun runStep(double stepStops, int latency, AeParams params)
{
    const auto scene = test::logNormalScene(4096, 1.0 / 20000.0, 0.7);
    AutoExposure ae(params, splitExposure(1000, params.limits, params.flicker));
    std::deque<ExposureSetting> inFlight(std::size_t(latency - 1), ae.current());
    ExposureSetting applied = ae.current();
    StepRun run;
    const int stepFrame = 40, frames = 80;
    for (int f = 0; f < frames; ++f) {
        const double scale = f >= stepFrame ? std::exp2(stepStops) : 1.0;
        const auto st = test::frameStats(scene, scale, applied.total(), std::uint64_t(f));
        run.level.push_back(st.meanLevel());
        inFlight.push_back(ae.update(st, applied));
        applied = inFlight.front();
        inFlight.pop_front();
    }
    const double target = params.targetMean;
    for (int f = frames - 1; f >= stepFrame; --f)
        if (std::abs(run.level[std::size_t(f)] / target - 1) > 0.05) {
            run.settleFrames = f + 1 - stepFrame;
            break;
        }
    if (run.settleFrames < 0)
        run.settleFrames = 0;
    // Overshoot: past the target on the side opposite to where the step put it.
    const double side = run.level[std::size_t(stepFrame)] > target ? 1 : -1;
    int lastSign = 0;
    for (int f = stepFrame; f < frames; ++f) {
        const double err = run.level[std::size_t(f)] / target - 1;
        run.overshoot = std::max(run.overshoot, -side * err);
        const int sign = err > 0.05 ? 1 : err < -0.05 ? -1 : 0;
        if (sign != 0 && lastSign != 0 && sign != lastSign)
            ++run.crossings;
        if (sign != 0)
            lastSign = sign;
    }
    return run;
}

} // namespace

TEST_CASE("auto-exposure converges after a 5-stop step without overshoot or oscillation",
          "[exposure]")
{
    AeParams p;
    p.limits.maxExposureUs = 33000;
    for (int latency : {1, 2})
        for (double step : {5.0, -5.0}) {
            const StepRun run = runStep(step, latency, p);
            std::string levels;
            for (int f = 38; f < 56; ++f)
                levels += " " + std::to_string(run.level[std::size_t(f)]);
            INFO("levels from frame 38:" << levels);
            INFO("latency " << latency << " step " << step << " stops: settled in "
                            << run.settleFrames << " frames, overshoot " << run.overshoot
                            << ", crossings " << run.crossings);
            // Converged before the step too.
            CHECK(std::abs(run.level[39] / p.targetMean - 1) < 0.05);
            CHECK(run.settleFrames <= 10);
            CHECK(run.overshoot <= 0.10);
            CHECK(run.crossings == 0);
        }
}

TEST_CASE("auto-exposure keeps the highlight percentile below its bound", "[exposure]")
{
    AeParams p;
    p.highlightPercentile = 0.99;
    p.highlightBound = 0.6;
    // Wide scene: at mean 0.18 its 99th percentile would clip.
    const auto scene = test::logNormalScene(4096, 1.0 / 20000.0, 2.0);
    AutoExposure ae(p);
    ExposureSetting applied = ae.current();
    FrameStats st;
    for (int f = 0; f < 40; ++f) {
        st = test::frameStats(scene, 1.0, applied.total(), std::uint64_t(f));
        applied = ae.update(st, applied);
    }
    st = test::frameStats(scene, 1.0, applied.total(), 40);
    CHECK(st.percentileLevel(0.99) <= 0.6 * 1.05);
    CHECK(st.percentileLevel(0.99) >= 0.6 * 0.9);
    CHECK(st.meanLevel() < p.targetMean);
}

TEST_CASE("auto-exposure respects the driver limits in the dark", "[exposure]")
{
    AeParams p;
    p.limits.maxExposureUs = 20000;
    p.limits.maxAnalogGain = 4;
    p.limits.maxDigitalGain = 2;
    p.flicker = Flicker::hz50;
    const auto scene = test::logNormalScene(1024, 1e-9, 0.5);
    AutoExposure ae(p);
    ExposureSetting applied = ae.current();
    for (int f = 0; f < 20; ++f)
        applied = ae.update(test::frameStats(scene, 1.0, applied.total(), std::uint64_t(f)), applied);
    CHECK(applied.exposureUs == Approx(20000));
    CHECK(applied.analogGain == Approx(4));
    CHECK(applied.digitalGain == Approx(2));
}
