// Exposure controller: mode parsing, global mode, HDR pairs, frame-synchronous plans and attribution.
#include "camhead/exposure/schedule.hpp"
#include "sim_sensor.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <tuple>

using namespace camhead;
using namespace camhead::exposure;

TEST_CASE("mode arguments", "[exposure]")
{
    ControllerConfig c;
    REQUIRE(parseAeMode("global", c));
    CHECK(c.ae == AeMode::global);
    REQUIRE(parseAeMode("fixed:8000", c));
    CHECK(c.ae == AeMode::fixed);
    CHECK(c.fixedExposureUs == 8000);
    auto bad = parseAeMode("fixed:-3", c);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("--ae fixed:-3") != std::string::npos);
    // The range of every fixed:US parser (the socket's "set" under --hdr pairs took 1e9 and
    // 1e20 before: attacker finding).
    REQUIRE(parseAeMode("fixed:10000000", c));
    for (const char* text : {"fixed:10000001", "fixed:99999999999999999999", "fixed:0.5", "fixed:nan"}) {
        INFO(text);
        auto refused = parseAeMode(text, c);
        REQUIRE_FALSE(refused);
        CHECK(refused.error().message().find("exposure must be microseconds in 1..10000000") != std::string::npos);
    }
    REQUIRE_FALSE(parseAeMode("auto", c));
    REQUIRE(parseHdrMode("pairs", c));
    CHECK(c.hdr == HdrMode::pairs);
    REQUIRE_FALSE(parseHdrMode("triples", c));
    REQUIRE(parseHdrRatio("8", c));
    CHECK(c.hdrRatio == 8);
    REQUIRE(parseHdrRatio("adaptive", c));
    CHECK(c.hdrRatio == 0);
    CHECK_FALSE(c.coverage);
    REQUIRE(parseHdrRatio("coverage", c));
    CHECK(c.coverage);
    REQUIRE(parseHdrRatio("4", c));
    CHECK_FALSE(c.coverage);
    auto r = parseHdrRatio("0.5", c);
    REQUIRE_FALSE(r);
    CHECK(r.error().message().find("--hdr-ratio 0.5") != std::string::npos);
    REQUIRE_FALSE(ExposureController::create(c, 4)); // pairs without classes
}

namespace {

// Four cameras looking at scenes of different brightness, the plan applies
// on frame N + latency for all of them at once.
struct Head {
    std::vector<std::vector<double>> scenes;
    std::vector<FrameStats> frame(std::uint64_t f, const std::vector<CameraExposure>& exposures) const
    {
        std::vector<FrameStats> s;
        for (std::size_t c = 0; c < scenes.size(); ++c)
            s.push_back(test::frameStats(scenes[c], 1.0, exposures[c].setting.total(), f));
        return s;
    }
};

// A long and a short camera both looking at `scene`, the controller after `frames` frames.
ExposureController settledPair(const ControllerConfig& c, const std::vector<double>& scene, int frames)
{
    Head head;
    head.scenes = {scene, scene};
    auto ctl = ExposureController::create(c, 2, {ExposureClass::long_, ExposureClass::short_});
    REQUIRE(ctl);
    for (std::uint64_t f = 0; f < std::uint64_t(frames); ++f)
        REQUIRE(ctl->onFrame(f, head.frame(f, ctl->inEffect(f))));
    return std::move(*ctl);
}

Head fourCameras()
{
    Head h;
    for (int c = 0; c < 4; ++c)
        h.scenes.push_back(test::logNormalScene(2048, std::exp2(c) / 40000.0, 0.8, std::uint64_t(c + 1)));
    return h;
}

} // namespace

TEST_CASE("global mode: one exposure for every camera; on: one per camera", "[exposure]")
{
    const Head head = fourCameras();
    for (AeMode mode : {AeMode::global, AeMode::on}) {
        ControllerConfig c;
        c.ae = mode;
        auto ctl = ExposureController::create(c, 4);
        REQUIRE(ctl);
        for (std::uint64_t f = 0; f < 40; ++f) {
            REQUIRE(ctl->onFrame(f, head.frame(f, ctl->inEffect(f))));
            if (mode == AeMode::global) // while converging too
                for (const auto& cam : ctl->inEffect(f + 2))
                    CHECK(cam.setting == ctl->inEffect(f + 2)[0].setting);
        }
        const auto& e = ctl->inEffect(40);
        if (mode == AeMode::global) {
            for (const auto& cam : e)
                CHECK(cam.setting == e[0].setting);
            const auto sum = combineStats(head.frame(40, e));
            CHECK(sum->meanLevel() == Approx(c.params.targetMean).epsilon(0.05));
        } else {
            for (std::size_t i = 1; i < 4; ++i)
                CHECK(e[i].setting.total() == Approx(e[0].setting.total() / std::exp2(double(i))).epsilon(0.08));
        }
    }
}

TEST_CASE("plans switch every camera on frame N+k and statistics keep their exposure",
          "[exposure]")
{
    const Head head = fourCameras();
    ControllerConfig c;
    c.latencyFrames = 2;
    c.ae = AeMode::global;
    c.hdr = HdrMode::pairs;
    c.hdrRatio = 8;
    const std::vector<ExposureClass> classes{ExposureClass::long_, ExposureClass::short_,
                                             ExposureClass::long_, ExposureClass::short_};
    auto ctl = ExposureController::create(c, 4, classes);
    REQUIRE(ctl);
    std::uint64_t lastApply = 0;
    for (std::uint64_t f = 0; f < 30; ++f) {
        const auto before = ctl->inEffect(f);
        auto plan = ctl->onFrame(f, head.frame(f, before));
        REQUIRE(plan);
        if (*plan) {
            CHECK((*plan)->applyFrame == f + 2);
            CHECK((*plan)->cameras.size() == 4);
            lastApply = (*plan)->applyFrame;
            // The frames in flight keep the exposure they were taken with.
            CHECK(ctl->inEffect(f) == before);
            CHECK(ctl->inEffect(f + 2) == (*plan)->cameras);
        }
        const auto& e = ctl->inEffect(f);
        CHECK(e[0].setting.total() == Approx(8 * e[1].setting.total()).epsilon(1e-6));
        CHECK(e[1].cls == ExposureClass::short_);
    }
    CHECK(lastApply > 0);
    // Statistics of the wrong frame or camera count are refused by name.
    auto wrong = ctl->onFrame(31, head.frame(30, ctl->inEffect(30)));
    REQUIRE_FALSE(wrong);
    CHECK(wrong.error().message().find("frame 30") != std::string::npos);
}

TEST_CASE("adaptive HDR ratio: short class protects highlights, long class lifts shadows", "[exposure]")
{
    // Long-class cameras see a dim scene, short-class ones a bright one.
    Head head;
    head.scenes.push_back(test::logNormalScene(2048, 1.0 / 40000.0, 0.5, 1));
    head.scenes.push_back(test::logNormalScene(2048, 32.0 / 40000.0, 0.5, 2));
    ControllerConfig c;
    c.hdr = HdrMode::pairs;
    c.hdrRatio = 0;
    // The shadows' 1st percentile at 0.1 and the short class a stop under the
    // mean target want a ratio of about 80 here.
    c.maxAdaptiveRatio = 256;
    auto ctl = ExposureController::create(c, 2, {ExposureClass::long_, ExposureClass::short_});
    REQUIRE(ctl);
    for (std::uint64_t f = 0; f < 60; ++f)
        REQUIRE(ctl->onFrame(f, head.frame(f, ctl->inEffect(f))));
    CHECK(ctl->ratio() >= 16);
    const auto st = head.frame(60, ctl->inEffect(60));
    CHECK(st[1].percentileLevel(0.99) <= c.params.highlightBound * 1.1);
    CHECK(st[0].percentileLevel(c.shadowPercentile) == Approx(c.shadowLevel).epsilon(0.15));
    CHECK(ctl->ratio() < 256); // not pinned at the maximum
}

TEST_CASE("HDR pairs: the short class holds highlights a few of its pixels see, but not light sources", "[exposure]")
{
    ControllerConfig c;
    c.hdr = HdrMode::pairs;
    c.hdrRatio = 4;
    const double median = 1.0 / 40000.0;
    // Median of the short camera's levels after 40 frames on `scene`.
    auto settle = [&](const std::vector<double>& scene, double& brightLevel) {
        const auto ctl = settledPair(c, scene, 40);
        const double total = ctl.inEffect(40)[1].setting.total();
        CHECK(ctl.inEffect(40)[0].setting.total() == Approx(4 * total));
        brightLevel = scene.back() * total;
        return median * total;
    };
    auto scene = test::logNormalScene(2048, median, 0.2, 7);
    double bright = 0;
    // Without highlights the short class sits a stop (half the ratio) under the mean target.
    const double plain = settle(scene, bright);
    CHECK(plain == Approx(c.params.targetMean / 2).epsilon(0.1));
    // 0.5% of the pixels 20x the median: above the 99th percentile, so one
    // exposure would saturate them; the short class keeps them under the bound.
    for (std::size_t i = scene.size() - 10; i < scene.size(); ++i)
        scene[i] = 20 * median;
    const double held = settle(scene, bright);
    CHECK(held < 0.6 * plain);
    CHECK(bright <= c.params.highlightBound * 1.05);
    // The same pixels 1000x the median (a lamp): about 1.5 stops under (the
    // saturated lamp also lifts the mean a little), not down to the lamp.
    for (std::size_t i = scene.size() - 10; i < scene.size(); ++i)
        scene[i] = 1000 * median;
    const double lamp = settle(scene, bright);
    const double limit = plain / std::exp2(c.shortHighlightMaxStops);
    CHECK(lamp > 0.8 * limit);
    CHECK(lamp < 1.1 * limit);
    CHECK(bright > 1);
    // Bad parameters are refused by name.
    c.shortHighlightPercentile = 1.5;
    auto bad = ExposureController::create(c, 2, {ExposureClass::long_, ExposureClass::short_});
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("short-class highlight percentile") != std::string::npos);
    c.shortHighlightPercentile = 0.999;
    c.shortHighlightMaxStops = -1;
    CHECK_FALSE(ExposureController::create(c, 2, {ExposureClass::long_, ExposureClass::short_}));
}

TEST_CASE("coverage placement: both ends of a scene wider than one exposure, not a lamp", "[exposure]")
{
    // Both cameras see every pixel (one overlap): 3/4 of the scene around a median, 1/4 ten
    // stops brighter; one exposure holds ~5.9 stops, so the pair needs a ratio of ~2^4 or more.
    const double median = 1.0 / 40000.0;
    auto scene = test::logNormalScene(2048, median, 0.3, 3);
    for (std::size_t i = 0; i < scene.size() / 4; ++i)
        scene[i] *= 1024;
    ControllerConfig c;
    c.hdr = HdrMode::pairs;
    c.coverage = true;
    c.classPixels = {0, 0, 1};
    auto inWindow = [](double level) { return level > 0.02 && level < 0.98; };
    auto settle = [&](const std::vector<double>& s) {
        const auto ctl = settledPair(c, s, 30);
        return std::pair{ctl.inEffect(30)[0].setting.total(), ctl.inEffect(30)[1].setting.total()};
    };
    auto [tl, ts] = settle(scene);
    INFO("long " << tl << " us, short " << ts << " us");
    CHECK(tl / ts >= 16);
    CHECK(inWindow(median * tl));
    CHECK(inWindow(1024 * median * ts));
    // A lamp (0.2 % of the pixels 2^20 over the median, beyond the sensor's shortest
    // exposure) costs less than the rest would: the pair keeps both ends.
    for (std::size_t i = scene.size() - 4; i < scene.size(); ++i)
        scene[i] = median * 1048576;
    std::tie(tl, ts) = settle(scene);
    CHECK(inWindow(median * tl));
    CHECK(inWindow(1024 * median * ts));
    // A scene one exposure holds: both classes hold all of it.
    const auto narrow = test::logNormalScene(2048, median, 0.3, 4);
    std::tie(tl, ts) = settle(narrow);
    const auto [lo, hi] = std::minmax_element(narrow.begin(), narrow.end());
    CHECK(inWindow(*lo * tl));
    CHECK(inWindow(*hi * ts));
    // --ae fixed:US pins the long class; coverage still places the short one under it (a
    // fixed ratio of 4 would clip the bright quarter: 1024 x median x 750 us is 19).
    scene.resize(scene.size() - 4);
    c.ae = AeMode::fixed;
    c.fixedExposureUs = 3000;
    std::tie(tl, ts) = settle(scene);
    INFO("pinned long " << tl << " us, short " << ts << " us");
    CHECK(tl == Approx(3000).epsilon(0.01));
    CHECK(inWindow(median * tl));
    CHECK(tl / ts >= 16);
    CHECK(inWindow(1024 * median * ts));
}

TEST_CASE("coverage placement: highlights the short class saturates are scene range to reveal", "[exposure]")
{
    // 80 % of the scene around a median, 5 % of shadows 5 stops under it and 15 % of
    // highlights 7 stops over it (sky): 12 stops and the spread, more than a pair holds without a
    // gap between its windows (~11.8). At the start (10 ms) the highlights saturate the short
    // class: the pair must reveal them (15 % of the pixels) and give up the shadows (5 %), not
    // hold the shadows' range it sees and leave the saturated highlights it cannot see.
    const double median = 1.0 / 40000.0;
    auto scene = test::logNormalScene(2000, median, 0.3, 5);
    for (std::size_t i = 0; i < 100; ++i)
        scene[i] /= 32;
    for (std::size_t i = 100; i < 400; ++i)
        scene[i] *= 128;
    ControllerConfig c;
    c.hdr = HdrMode::pairs;
    c.coverage = true;
    c.classPixels = {0, 0, 1};
    const auto ctl = settledPair(c, scene, 30);
    const double tl = ctl.inEffect(30)[0].setting.total(), ts = ctl.inEffect(30)[1].setting.total();
    INFO("long " << tl << " us, short " << ts << " us");
    auto held = [&](std::size_t from, std::size_t to) {
        std::size_t n = 0;
        for (std::size_t i = from; i < to; ++i) {
            const double l = scene[i] * tl, s = scene[i] * ts;
            n += (l > 0.02 && l < 0.98) || (s > 0.02 && s < 0.98) ? 1 : 0;
        }
        return double(n) / double(to - from);
    };
    CHECK(held(100, 400) > 0.95); // the highlights
    CHECK(held(400, scene.size()) > 0.99); // the median's pixels
}
