// The emulated head's main job (issue 19): `tools/camhead run` is camheadd on emu-ring8 viewing
// the shared photo at 2048x1024.
//
//   emu.camrx_receive_1640x1232   one IMX219 frame through the receiver model (bilinear RGGB
//                                 demosaic into a ring slot and the statistics) against
//                                 capture::importFrame of the same frame as V4L2 SRGGB10,
//                                 which runs the per-pixel clamped loop the model ran before
//                                 (the same arithmetic; the bench first checks both write
//                                 the same bytes and the same statistics)
//   camheadd.frame_2048x1024      wall seconds per streamed frame (--stats-json fps.wall,
//                                 kFrames frames, a panorama PNG at the end)
//   camheadd.first_panorama_2048x1024  wall seconds from the start to panorama-0001.png
//                                 written (scene load, bring-up, the LUT from the warmed
//                                 cache, the sensors' tables, the first stitch, the PNG)
//
// The camheadd entries compare this build against CAMHEAD_BENCH_BASELINE_DAEMON, another
// camheadd binary (e.g. built from the commit before a change) run the same way in the same
// process; without it the baseline is this build again (ratio about 1, and the label says so).
#include "bench_pair.hpp"

#include "camhead/capture/frame_import.hpp"
#include "camhead/hal/emu/camrx_model.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/regs/panohead/camrx.hpp"
#include "camhead/regs/regmap.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <random>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace {

using namespace camhead;
using namespace camhead::hal::emu;
namespace camrx = regs::panohead::camrx;

constexpr int kWidth = 1640, kHeight = 1232;
constexpr std::uint32_t kStride = 1640 * 6 + 64 - (1640 * 6) % 64;
constexpr std::uint64_t kBase = 0x1000'0000;
constexpr int kFrames = 30;

// ---- receiver ----

struct Receiver {
    EmuMemory memory{kBase, std::size_t(kStride) * kHeight * 3};
    CamrxModel rx{"camrx0", *regs::findDesign("panohead")->findIpCore("camrx"), memory};
    RawFrame frame;
    std::vector<std::uint8_t> v4l2;        // the frame as SRGGB10 little-endian bytes
    std::vector<std::uint8_t> imported;    // importFrame's RGB48 output, stride kStride
    capture::StreamFormat format{kWidth, kHeight, capture::PixelFormat::srggb10, kWidth * 2, 0, 0};

    Receiver()
    {
        bool ok = rx.mmioWrite(camrx::GEOMETRY::offset, camrx::GEOMETRY::WIDTH::make(kWidth) |
                                                            camrx::GEOMETRY::HEIGHT::make(kHeight)) &&
                  rx.mmioWrite(camrx::PIXEL_FORMAT::offset,
                               camrx::PIXEL_FORMAT::FORMAT::make(camrx::PIXEL_FORMAT::FORMAT::RAW10)) &&
                  rx.mmioWrite(camrx::RING_STRIDE::offset, kStride) &&
                  rx.mmioWrite(camrx::CTRL::offset,
                               camrx::CTRL::ENABLE::make(1) | camrx::CTRL::STATS_ENABLE::make(1));
        for (std::uint32_t i = 0; i < 3; ++i)
            ok = ok && rx.mmioWrite(camrx::RING_ADDR::offset(i),
                                    std::uint32_t(kBase + std::uint64_t(i) * kStride * kHeight));
        if (!ok)
            throw std::runtime_error("cannot program the receiver model");
        frame.width = kWidth;
        frame.height = kHeight;
        frame.pixels.resize(std::size_t(kWidth) * kHeight);
        std::mt19937 rng(19);
        std::uniform_int_distribution<int> code(0, 1023);
        for (auto& p : frame.pixels) {
            p = static_cast<std::uint16_t>(code(rng));
            v4l2.push_back(static_cast<std::uint8_t>(p));
            v4l2.push_back(static_cast<std::uint8_t>(p >> 8));
        }
        imported.resize(std::size_t(kStride) * kHeight);
    }
    Result<capture::ImportStatistics> import()
    {
        capture::Frame f;
        f.pixels = v4l2;
        const std::uint32_t thresholds = *rx.peek("STAT_CLIP_THRESH");
        return capture::importFrame(f, format, imported, kStride,
                                    {camrx::STAT_CLIP_THRESH::LOW::get(thresholds),
                                     camrx::STAT_CLIP_THRESH::HIGH::get(thresholds)});
    }
    std::span<std::uint8_t> slot(int i) { return *memory.map(kBase + std::uint64_t(i) * kStride * kHeight, std::size_t(kStride) * kHeight); }
};

Receiver& receiver()
{
    static Receiver r;
    return r;
}

// Both paths write the same bytes and statistics, or the bench stops.
void checkReceiverAgreement()
{
    auto& r = receiver();
    if (!r.rx.receive(r.frame))
        throw std::runtime_error("receiver model refused the frame");
    auto stats = r.import();
    if (!stats)
        throw std::runtime_error(stats.error().message());
    const auto ours = r.slot(0);
    for (int y = 0; y < kHeight; ++y)
        if (!std::equal(ours.begin() + std::ptrdiff_t(y) * kStride,
                        ours.begin() + std::ptrdiff_t(y) * kStride + kWidth * 6,
                        r.imported.begin() + std::ptrdiff_t(y) * kStride))
            throw std::runtime_error("demosaic differs from capture::importFrame at row " + std::to_string(y));
    bool same = *r.rx.peek("STAT_CLIP_LOW") == stats->clipLow && *r.rx.peek("STAT_CLIP_HIGH") == stats->clipHigh;
    for (std::size_t i = 0; i < stats->histogram.size(); ++i)
        same = same && *r.rx.peek("HIST" + std::to_string(i)) == stats->histogram[i];
    if (!same)
        throw std::runtime_error("statistics differ from capture::importFrame");
}

// ---- camheadd ----

struct Daemon {
    std::string path;
    std::string label;
};

Daemon ours() { return {CAMHEAD_CAMHEADD, "this build"}; }

Daemon baseline()
{
    if (const char* other = std::getenv("CAMHEAD_BENCH_BASELINE_DAEMON"); other && *other)
        return {other, std::string("CAMHEAD_BENCH_BASELINE_DAEMON ") + other};
    return {CAMHEAD_CAMHEADD, "this build again (set CAMHEAD_BENCH_BASELINE_DAEMON to compare)"};
}

// Runs camheadd on emu-ring8 with `extra` flags, stdout and stderr to files under `dir`.
void runDaemon(const Daemon& daemon, const std::filesystem::path& dir, const std::vector<std::string>& extra)
{
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::vector<std::string> args = {daemon.path, "--board", "emu-ring8", "--scene",
                                     CAMHEAD_DATA_DIR "/scenes/pannellum_examplepano.jpg",
                                     "--output", "png:" + dir.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, (dir / "stdout.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, (dir / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0)
        throw std::runtime_error("cannot start " + daemon.path);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw std::runtime_error(daemon.path + " failed (status " + std::to_string(status) + ")");
}

std::filesystem::path scratch(const char* what)
{
    return std::filesystem::temp_directory_path() /
           ("camhead-bench-emu-" + std::string(what) + "-" + std::to_string(::getpid()));
}

double frameSeconds(const Daemon& daemon)
{
    const auto dir = scratch("frames");
    runDaemon(daemon, dir, {"--frames", std::to_string(kFrames), "--snapshot-every", "30",
                            "--stats-json", (dir / "stats.json").string()});
    std::ifstream in(dir / "stats.json");
    const double fps = nlohmann::json::parse(in)["fps"]["wall"].get<double>();
    std::filesystem::remove_all(dir);
    return 1.0 / fps;
}

// From --log-json: the wall_s of the event that says panorama-0001.png was written.
double firstPanoramaSeconds(const Daemon& daemon)
{
    const auto dir = scratch("first");
    runDaemon(daemon, dir, {"--frames", "1", "--snapshot-every", "1", "--log-json"});
    std::ifstream in(dir / "stderr.txt");
    std::string line;
    double seconds = -1;
    while (seconds < 0 && std::getline(in, line)) {
        const auto event = nlohmann::json::parse(line, nullptr, false);
        if (event.is_object() && event.value("event", "") == "output" &&
            event.value("msg", "").find("panorama-0001.png") != std::string::npos)
            seconds = event["wall_s"].get<double>();
    }
    std::filesystem::remove_all(dir);
    if (seconds < 0)
        throw std::runtime_error(daemon.path + " logged no panorama-0001.png");
    return seconds;
}

template <typename Measure>
void measureDaemon(benchmark::State& state, const Daemon& daemon, Measure measure)
{
    for (auto _ : state) {
        try {
            state.SetIterationTime(measure(daemon));
        } catch (const std::exception& e) {
            state.SkipWithError(e.what());
            return;
        }
    }
    state.SetLabel(daemon.label);
    double load[3] = {0, 0, 0};
    if (::getloadavg(load, 3) > 0)
        state.counters["loadavg_1min"] = load[0];
}

void registerDaemonPair(const std::string& entry, double (*measure)(const Daemon&))
{
    benchmark::RegisterBenchmark((entry + "/ours").c_str(),
                                 [measure](benchmark::State& s) { measureDaemon(s, ours(), measure); })
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1);
    benchmark::RegisterBenchmark((entry + "/baseline").c_str(),
                                 [measure](benchmark::State& s) { measureDaemon(s, baseline(), measure); })
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1);
}

} // namespace

int main(int argc, char** argv)
{
    try {
        checkReceiverAgreement();
        runDaemon(ours(), scratch("warm"), {"--frames", "1"}); // warms the LUT cache for both sides
        std::filesystem::remove_all(scratch("warm"));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_emu_stream: %s\n", e.what());
        return 1;
    }
    bench::registerPair(
        "emu.camrx_receive_1640x1232", "capture::importFrame (per-pixel clamped demosaic, statistics)",
        [](benchmark::State& state) {
            auto& r = receiver();
            for (auto _ : state)
                benchmark::DoNotOptimize(r.rx.receive(r.frame));
        },
        [](benchmark::State& state) {
            auto& r = receiver();
            for (auto _ : state)
                benchmark::DoNotOptimize(r.import());
        },
        benchmark::kMillisecond);
    registerDaemonPair("camheadd.frame_2048x1024", frameSeconds);
    registerDaemonPair("camheadd.first_panorama_2048x1024", firstPanoramaSeconds);
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
