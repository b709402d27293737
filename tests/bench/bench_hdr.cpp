// HDR benchmarks against OpenCV's photo module, with accuracy counters.
//
//   response.debevec_8bit_7x128x64    camhead Debevec-Malik (sparse normal equations, 150 samples, 8-bit codes of a
//                                     7-image bracket from the emulated sensor with a 0.6 power
//                                     response) vs cv::createCalibrateDebevec on the same images;
//                                     counters: normalized RMS of each curve against the true curve
//                                     and of ours against OpenCV's
//   hdr.merge_tonemap_1024x512        the stitcher model's HDR frame (LUT fetch of 8 ring cameras at
//                                     820x616, hat-weighted merge, fixed-point Reinhard) vs
//                                     cv::MergeDebevec + cv::TonemapReinhard on the two exposures per
//                                     output pixel already remapped to 1024x512 (the baseline does
//                                     no fetch or blending); counter: output Mpixel/s
#include "bench_pair.hpp"

#include "../exposure/bracket.hpp"
#include "../exposure/hdr_head.hpp"

#include <opencv2/photo.hpp>

#include <cmath>

namespace {

using namespace camhead;
using namespace camhead::exposure;

const std::vector<double> kTimes{1.0 / 64, 1.0 / 16, 1.0 / 4, 1, 4, 16, 64};

struct ResponseFixture {
    hal::emu::SensorPhysics physics;
    std::vector<BracketImage> bracket8; // 8-bit codes, 1 channel
    std::vector<cv::Mat> images;        // the same as CV_8UC3
    std::vector<float> times;
};

ResponseFixture& responseFixture()
{
    static ResponseFixture f = [] {
        ResponseFixture out;
        out.physics.responseExponent = 0.6;
        for (auto& im : test::renderBracket(out.physics, kTimes)) {
            for (auto& c : im.codes)
                c = std::uint16_t(c >> 2);
            cv::Mat m(im.height, im.width, CV_8UC3);
            for (int y = 0; y < im.height; ++y)
                for (int x = 0; x < im.width; ++x) {
                    const auto v = std::uint8_t(im.codes[std::size_t(y * im.width + x)]);
                    m.at<cv::Vec3b>(y, x) = {v, v, v};
                }
            out.images.push_back(m);
            out.times.push_back(float(im.exposure));
            out.bracket8.push_back(std::move(im));
        }
        return out;
    }();
    return f;
}

// OpenCV's response (256 x 1 x CV_32FC3, linear E dt) as a ResponseCurve of ln values, g(128) = 0.
ResponseCurve fromOpencv(const cv::Mat& response)
{
    ResponseCurve c;
    c.levels = 256;
    std::vector<double> g(256);
    for (int z = 0; z < 256; ++z)
        g[std::size_t(z)] = std::log(std::max(response.at<cv::Vec3f>(z)[1], 1e-12f));
    const double mid = g[128];
    for (auto& v : g)
        v -= mid;
    c.g.push_back(std::move(g));
    return c;
}

double curveRms(const ResponseCurve& a, const ResponseCurve& b, int from, int to)
{
    double sum = 0, lo = 1e300, hi = -1e300;
    for (int z = from; z <= to; ++z) {
        const double d = a.g[0][std::size_t(z)] - b.g[0][std::size_t(z)];
        sum += d * d;
        lo = std::min(lo, b.g[0][std::size_t(z)]);
        hi = std::max(hi, b.g[0][std::size_t(z)]);
    }
    return std::sqrt(sum / (to - from + 1)) / (hi - lo);
}

void responseOurs(benchmark::State& state)
{
    auto& f = responseFixture();
    ResponseOptions options{256, 30, 150};
    ResponseCurve curve;
    for (auto _ : state) {
        curve = *recoverResponse(f.bracket8, options);
        benchmark::DoNotOptimize(curve.g[0][0]);
    }
    cv::Mat cvResponse;
    cv::createCalibrateDebevec(150, 30)->process(f.images, cvResponse, f.times);
    state.counters["nrms_vs_true"] = test::normalizedRms(curve, f.physics, 25, 250);
    state.counters["nrms_vs_opencv"] = curveRms(curve, fromOpencv(cvResponse), 25, 250);
}

void responseBaseline(benchmark::State& state)
{
    auto& f = responseFixture();
    auto calibrate = cv::createCalibrateDebevec(150, 30);
    cv::Mat response;
    for (auto _ : state) {
        calibrate->process(f.images, response, f.times);
        benchmark::DoNotOptimize(response.data);
    }
    state.counters["nrms_vs_true"] = test::normalizedRms(fromOpencv(response), f.physics, 25, 250);
}

struct MergeFixture {
    std::unique_ptr<test::HdrHead> head;
    hal::emu::RadianceMap map;
    test::HdrResult result;
    std::vector<cv::Mat> pair; // CV_8UC3 long / short per output pixel
    std::vector<float> times;
};

MergeFixture& mergeFixture()
{
    static MergeFixture f = [] {
        MergeFixture out;
        out.head = std::make_unique<test::HdrHead>(2, 1024);
        out.map = test::loadHdrMap("courtyard");
        out.head->view(out.map);
        ControllerConfig config;
        config.hdr = HdrMode::pairs;
        config.hdrRatio = 8;
        out.result = out.head->run(config, 6);
        // The two classes' nearest source codes per output pixel, for OpenCV.
        const auto& lut = out.head->lut();
        for (int i = 0; i < 2; ++i)
            out.pair.emplace_back(lut.grid.height, lut.grid.width, CV_8UC3, cv::Scalar(0, 0, 0));
        for (int v = 0; v < lut.grid.height; ++v)
            for (int u = 0; u < lut.grid.width; ++u)
                for (int slot = 0; slot < lut.k; ++slot) {
                    const auto c = lut.at(u, v, slot);
                    if (c.empty())
                        continue;
                    const int cls = int(out.result.exposures[c.camera].cls);
                    const std::uint8_t* px = out.head->source(c.camera) +
                                             std::size_t(std::lround(c.sourceY())) * out.head->sourceStride() +
                                             std::size_t(std::lround(c.sourceX())) * 6;
                    const auto code = std::uint8_t((px[0] | px[1] << 8) >> 2);
                    out.pair[std::size_t(cls)].at<cv::Vec3b>(v, u) = {code, code, code};
                }
        for (int cls = 0; cls < 2; ++cls)
            for (const auto& e : out.result.exposures)
                if (int(e.cls) == cls) {
                    out.times.push_back(float(e.setting.total() / test::kReferenceUs));
                    break;
                }
        return out;
    }();
    return f;
}

void mergeOurs(benchmark::State& state)
{
    auto& f = mergeFixture();
    for (auto _ : state)
        if (!f.head->stitch(f.result.exposures))
            state.SkipWithError("stitch failed");
    const auto& g = f.head->lut().grid;
    state.counters["Mpixel/s"] = benchmark::Counter(double(g.width) * g.height * 1e-6,
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

void mergeBaseline(benchmark::State& state)
{
    auto& f = mergeFixture();
    auto merge = cv::createMergeDebevec();
    auto tonemap = cv::createTonemapReinhard();
    cv::Mat hdr, ldr;
    for (auto _ : state) {
        merge->process(f.pair, hdr, f.times);
        tonemap->process(hdr, ldr);
        benchmark::DoNotOptimize(ldr.data);
    }
    state.counters["Mpixel/s"] = benchmark::Counter(double(hdr.cols) * hdr.rows * 1e-6,
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

const bool registered = [] {
    bench::registerPair("response.debevec_8bit_7x128x64", "cv::createCalibrateDebevec", responseOurs,
                        responseBaseline, benchmark::kMillisecond);
    bench::registerPair("hdr.merge_tonemap_1024x512", "cv::MergeDebevec+TonemapReinhard", mergeOurs,
                        mergeBaseline, benchmark::kMillisecond);
    return true;
}();

} // namespace

BENCHMARK_MAIN();
