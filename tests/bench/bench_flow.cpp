// Flow-filter throughput and accuracy against OpenCV DIS (ULTRAFAST, FAST) and Farneback.
//
//   flow.<WxH>.maxflow<M>   the float flow-filter (ours) with maxflow M in {1, 2, 4, 8}
//                           vs DIS ULTRAFAST, per frame
//   flow.<WxH>.dis_fast     ours at maxflow 4 vs DIS FAST
//   flow.<WxH>.farneback    ours at maxflow 4 vs Farneback (pyr 0.5, 3 levels, win 15)
//   flow.<WxH>.maxflow<M>.finest1  ours with Params::finestLevel 1 vs DIS ULTRAFAST
//                           (every M at 640x480, M = 4 at the other sizes)
//   flow.640x480.maxflow1[.finest1].slow  the same motion at 0.4x (under 1 px
//                           per frame), where maxflow 1 is not clamped, vs DIS ULTRAFAST
//
// at 320x240, 640x480 and 1024x544. Frames: a real image (Middlebury basketball
// frame 1 from the shared data, resized) seen by a camera that turns by 0.25 deg
// and zooms by 0.4 % per frame about the image centre, rendered with bilinear
// warps, so the ground-truth flow of every pixel is known. Counters:
//   fps  frames per second (one push, or one frame pair for the baselines)
//   epe  average endpoint error in pixels over frames 30..39 of that sequence
//        (the filter has converged by then; the baselines see each pair afresh),
//        16 pixels from the edges ignored
//   clamp_floor  (ours) the EPE of the ground truth clamped to +-maxflow: what
//        the clamp alone costs; the corners move up to ~2.2 px per frame at VGA,
//        so maxflow 1 cannot represent them
//   finest  (ours) Params::finestLevel; the .finest1 rows stop the update one
//        level above the input resolution, as DIS ULTRAFAST (finest_scale 2) does
// Ours uses Params::forMaxflow with levels down to a ~30-row coarsest image
// (4 at 320x240, 5 at 640x480 and 1024x544).
// Everything runs on one thread (ours with Params::threads = 1, OpenCV with
// cv::setNumThreads(1)) so the comparison does not depend on the machine's load;
// that is the like-for-like comparison. Four more rows use every core:
//   flow.640x480.maxflow<2|4>[.finest1].allcores   ours with Params::threads = the machine's
//                           hardware threads vs DIS ULTRAFAST with OpenCV's default
//                           threading
#include "bench_pair.hpp"

#include "camhead/flow/flow_filter.hpp"
#include "camhead/image/image.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <thread>
#include <tuple>

namespace {

using namespace camhead;

constexpr int kFrames = 40, kFirstScored = 30, kMargin = 16;
constexpr double kTurn = 0.25 * CV_PI / 180.0, kZoom = 1.004;

struct Sequence {
    std::vector<cv::Mat> frames; // CV_8UC1
    cv::Mat gtU, gtV;            // CV_32F, the same for every consecutive pair
};

cv::Mat baseImage()
{
    static const cv::Mat grey = [] {
        const std::string file = std::string(CAMHEAD_DATA_DIR) + "/flow/mexopencv_basketball1.png";
        auto img = image::readPng8(file);
        if (!img) {
            std::fprintf(stderr, "bench_flow: %s\n", img.error().describe().c_str());
            std::exit(1);
        }
        cv::Mat rgb(img->height, img->width, img->channels == 3 ? CV_8UC3 : CV_8UC1, img->samples.data());
        cv::Mat g;
        if (img->channels == 3)
            cv::cvtColor(rgb, g, cv::COLOR_RGB2GRAY);
        else
            g = rgb.clone();
        return g;
    }();
    return grey;
}

// Frame k samples the base at c + zoom^-k R(-k turn) (x - c): the camera turns
// and zooms in, so the samples never leave the image.
const Sequence& sequence(int w, int h, double speed = 1.0)
{
    static std::map<std::tuple<int, int, double>, Sequence> cache;
    auto [it, fresh] = cache.try_emplace({w, h, speed});
    if (!fresh)
        return it->second;
    Sequence& s = it->second;
    cv::Mat base;
    cv::resize(baseImage(), base, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
    auto inverseMap = [&](int k) {
        const double a = -kTurn * speed * k, z = std::pow(kZoom, -speed * k);
        const double c = z * std::cos(a), si = z * std::sin(a);
        return cv::Matx23d(c, -si, cx - c * cx + si * cy, si, c, cy - si * cx - c * cy);
    };
    for (int k = 0; k < kFrames; ++k) {
        cv::Mat frame;
        cv::warpAffine(base, frame, inverseMap(k), base.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                       cv::BORDER_REPLICATE);
        s.frames.push_back(frame);
    }
    const cv::Matx23d m = inverseMap(1); // new pixel -> its position in the previous frame
    s.gtU.create(h, w, CV_32F);
    s.gtV.create(h, w, CV_32F);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            s.gtU.at<float>(y, x) = float(x - (m(0, 0) * x + m(0, 1) * y + m(0, 2)));
            s.gtV.at<float>(y, x) = float(y - (m(1, 0) * x + m(1, 1) * y + m(1, 2)));
        }
    return s;
}

double endpointError(const cv::Mat& u, const cv::Mat& v, const Sequence& s)
{
    double sum = 0;
    long n = 0;
    for (int y = kMargin; y < u.rows - kMargin; ++y)
        for (int x = kMargin; x < u.cols - kMargin; ++x) {
            sum += std::hypot(u.at<float>(y, x) - s.gtU.at<float>(y, x), v.at<float>(y, x) - s.gtV.at<float>(y, x));
            ++n;
        }
    return sum / double(n);
}

// The error a flow clamped to +-maxflow per component cannot go below: the
// ground truth against itself clamped, over the scored window. Non-zero where
// the sequence moves faster than maxflow (its corners at maxflow 1).
double clampFloor(const Sequence& s, float maxflow)
{
    cv::Mat u, v;
    cv::min(cv::max(s.gtU, -maxflow), maxflow, u);
    cv::min(cv::max(s.gtV, -maxflow), maxflow, v);
    return endpointError(u, v, s);
}

// Levels down to a coarsest image about 30 rows high (the coarsest level
// carries the flow over frames), Table 2.10 gamma and smoothing otherwise.
int levelsFor(int h)
{
    int levels = 1;
    while (h >> levels >= 30 && levels < 6)
        ++levels;
    return levels;
}

int allCores() { return int(std::clamp(std::thread::hardware_concurrency(), 1u, 64u)); }

std::unique_ptr<flow::FlowFilter> makeFilter(int w, int h, float maxflow, int threads = 1, int finest = 0)
{
    flow::Params params = flow::Params::forMaxflow(maxflow, levelsFor(h));
    params.threads = threads;
    params.finestLevel = finest;
    auto f = flow::FlowFilter::create(w, h, params);
    if (!f) {
        std::fprintf(stderr, "bench_flow: %s\n", f.error().describe().c_str());
        std::exit(1);
    }
    return std::make_unique<flow::FlowFilter>(std::move(*f));
}

void push(flow::FlowFilter& f, const cv::Mat& frame)
{
    if (!f.push({frame.data, frame.total()}, frame.step))
        std::exit(1);
}

double oursError(int w, int h, float maxflow, int threads, int finest, double speed)
{
    const Sequence& s = sequence(w, h, speed);
    auto f = makeFilter(w, h, maxflow, threads, finest);
    double sum = 0;
    for (int k = 0; k < kFrames; ++k) {
        push(*f, s.frames[std::size_t(k)]);
        if (k >= kFirstScored) {
            const flow::FlowField fl = f->flow();
            const cv::Mat u(h, w, CV_32F, const_cast<float*>(fl.u.data.data()));
            const cv::Mat v(h, w, CV_32F, const_cast<float*>(fl.v.data.data()));
            sum += endpointError(u, v, s);
        }
    }
    return sum / (kFrames - kFirstScored);
}

template <typename Method> double pairError(int w, int h, Method&& method, double speed)
{
    const Sequence& s = sequence(w, h, speed);
    double sum = 0;
    for (int k = kFirstScored; k < kFrames; ++k) {
        cv::Mat fl, uv[2];
        method(s.frames[std::size_t(k - 1)], s.frames[std::size_t(k)], fl);
        cv::split(fl, uv);
        sum += endpointError(uv[0], uv[1], s);
    }
    return sum / (kFrames - kFirstScored);
}

void runOurs(benchmark::State& state, int w, int h, float maxflow, int threads = 1, int finest = 0, double speed = 1.0)
{
    const Sequence& s = sequence(w, h, speed);
    auto f = makeFilter(w, h, maxflow, threads, finest);
    std::size_t k = 0;
    for (auto _ : state) {
        push(*f, s.frames[k]);
        benchmark::DoNotOptimize(f->flowU().data.data());
        k = (k + 1) % s.frames.size();
    }
    state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["epe"] = oursError(w, h, maxflow, threads, finest, speed);
    state.counters["threads"] = threads;
    state.counters["finest"] = finest;
    state.counters["clamp_floor"] = clampFloor(s, maxflow);
}

// OpenCV runs on `threads` threads (-1: its default) for one benchmark, one
// thread again afterwards.
template <typename Method>
void runPairs(benchmark::State& state, int w, int h, Method method, int threads = 1, double speed = 1.0)
{
    cv::setNumThreads(threads);
    const Sequence& s = sequence(w, h, speed);
    cv::Mat fl;
    std::size_t k = 1;
    for (auto _ : state) {
        method(s.frames[k - 1], s.frames[k], fl);
        benchmark::DoNotOptimize(fl.data);
        k = k + 1 < s.frames.size() ? k + 1 : 1;
    }
    state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["epe"] = pairError(w, h, method, speed);
    state.counters["threads"] = cv::getNumThreads();
    cv::setNumThreads(1);
}

auto dis(int preset)
{
    auto d = std::shared_ptr<cv::DISOpticalFlow>(cv::DISOpticalFlow::create(preset));
    return [d](const cv::Mat& a, const cv::Mat& b, cv::Mat& out) { d->calc(a, b, out); };
}

void farneback(const cv::Mat& a, const cv::Mat& b, cv::Mat& out)
{
    cv::calcOpticalFlowFarneback(a, b, out, 0.5, 3, 15, 3, 5, 1.2, 0);
}

void registerAll()
{
    for (auto [w, h] : {std::pair{320, 240}, {640, 480}, {1024, 544}}) {
        const std::string res = "flow." + std::to_string(w) + "x" + std::to_string(h);
        for (float maxflow : {1.0f, 2.0f, 4.0f, 8.0f})
            bench::registerPair(
                res + ".maxflow" + std::to_string(int(maxflow)), "OpenCV DIS ULTRAFAST",
                [=](benchmark::State& st) { runOurs(st, w, h, maxflow); },
                [=](benchmark::State& st) { runPairs(st, w, h, dis(cv::DISOpticalFlow::PRESET_ULTRAFAST)); },
                benchmark::kMicrosecond);
        bench::registerPair(
            res + ".dis_fast", "OpenCV DIS FAST", [=](benchmark::State& st) { runOurs(st, w, h, 4.0f); },
            [=](benchmark::State& st) { runPairs(st, w, h, dis(cv::DISOpticalFlow::PRESET_FAST)); },
            benchmark::kMicrosecond);
        bench::registerPair(
            res + ".farneback", "OpenCV Farneback", [=](benchmark::State& st) { runOurs(st, w, h, 4.0f); },
            [=](benchmark::State& st) { runPairs(st, w, h, farneback); }, benchmark::kMicrosecond);
    }
    // Like DIS ULTRAFAST (finest_scale 2), the update stops above the input
    // resolution: finest level 1, the input's flow up-sampled from it.
    // Every maxflow at VGA (the goal's resolution), maxflow 4 at the others.
    for (auto [w, h] : {std::pair{320, 240}, {640, 480}, {1024, 544}})
        for (float maxflow : {1.0f, 2.0f, 4.0f, 8.0f}) {
            if (w != 640 && maxflow != 4.0f)
                continue;
            bench::registerPair(
                "flow." + std::to_string(w) + "x" + std::to_string(h) + ".maxflow" + std::to_string(int(maxflow)) +
                    ".finest1",
                "OpenCV DIS ULTRAFAST", [=](benchmark::State& st) { runOurs(st, w, h, maxflow, 1, 1); },
                [=](benchmark::State& st) { runPairs(st, w, h, dis(cv::DISOpticalFlow::PRESET_ULTRAFAST)); },
                benchmark::kMicrosecond);
        }
    // maxflow 1 on the same motion at 0.4x (0.1 deg turn, 0.16 % zoom per
    // frame: below 1 px per frame everywhere at VGA), which it can represent.
    for (int finest : {0, 1})
        bench::registerPair(
            "flow.640x480.maxflow1" + std::string(finest ? ".finest1" : "") + ".slow", "OpenCV DIS ULTRAFAST",
            [=](benchmark::State& st) { runOurs(st, 640, 480, 1.0f, 1, finest, 0.4); },
            [=](benchmark::State& st) {
                runPairs(st, 640, 480, dis(cv::DISOpticalFlow::PRESET_ULTRAFAST), 1, 0.4);
            },
            benchmark::kMicrosecond);
    for (float maxflow : {2.0f, 4.0f})
        for (int finest : {0, 1})
            bench::registerPair(
                "flow.640x480.maxflow" + std::to_string(int(maxflow)) + (finest ? ".finest1" : "") + ".allcores",
                "OpenCV DIS ULTRAFAST, default threads",
                [=](benchmark::State& st) { runOurs(st, 640, 480, maxflow, allCores(), finest); },
                [=](benchmark::State& st) { runPairs(st, 640, 480, dis(cv::DISOpticalFlow::PRESET_ULTRAFAST), -1); },
                benchmark::kMicrosecond);
}

} // namespace

int main(int argc, char** argv)
{
    cv::setNumThreads(1);
    registerAll();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
