// camheadd's frame rate with one web viewer attached (/stream.mjpeg and /events, what the page
// opens) against the same run without --http: issue 23 asks for the former within 5 % of the
// latter. Each iteration is one camheadd run of kFrames frames on emu-ring8 viewing the shared
// photo; the time is wall seconds per frame of the streaming loop (--stats-json fps.wall,
// bring-up and the LUT excluded). The LUT cache is warmed first, so both sides load it.
#include "bench_pair.hpp"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace {

constexpr int kFrames = 30;

struct Run {
    double fps = 0;
    std::uint64_t jpegs = 0; // frames the viewer received
};

// camheadd with `extra` flags; with `viewer`, a client streams /stream.mjpeg and /events
// from the moment it serves until it exits.
Run runDaemon(const std::vector<std::string>& extra, bool viewer)
{
    const auto stats = std::filesystem::temp_directory_path() / ("camhead-bench-web-" + std::to_string(::getpid()) + ".json");
    std::vector<std::string> args = {CAMHEAD_CAMHEADD, "--board", "emu-ring8", "--scene",
                                     CAMHEAD_DATA_DIR "/scenes/pannellum_examplepano.jpg", "--frames",
                                     std::to_string(kFrames), "--size", "1024x512", "--ae", "on", "--stats-json",
                                     stats.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    int out[2];
    if (::pipe(out) != 0)
        throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    pid_t pid = 0;
    if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0)
        throw std::runtime_error("cannot start " + args[0]);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);

    std::atomic<int> port{0};
    std::atomic<std::uint64_t> jpegs{0};
    std::thread reader([&] {
        std::string text;
        char buffer[4096];
        ssize_t n;
        const std::regex serving(R"(serving http://127\.0\.0\.1:(\d+)/)");
        while ((n = ::read(out[0], buffer, sizeof buffer)) > 0) {
            text.append(buffer, std::size_t(n));
            std::smatch m;
            if (!port && std::regex_search(text, m, serving))
                port = std::stoi(m[1]);
        }
        ::close(out[0]);
    });
    std::vector<std::thread> clients;
    if (viewer) {
        while (!port) {
            int status = 0;
            if (::waitpid(pid, &status, WNOHANG) == pid)
                throw std::runtime_error("camheadd exited before serving");
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        for (const char* path : {"/stream.mjpeg", "/events"})
            clients.emplace_back([&, path] {
                httplib::Client c("127.0.0.1", port);
                c.set_read_timeout(30, 0);
                c.Get(path, [&](const char* data, std::size_t size) {
                    if (std::string_view(data, size).find("Content-Type: image/jpeg") != std::string_view::npos)
                        ++jpegs;
                    return true;
                });
            });
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    reader.join();
    for (auto& c : clients)
        c.join();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw std::runtime_error("camheadd failed (status " + std::to_string(status) + ")");
    std::ifstream in(stats);
    const auto doc = nlohmann::json::parse(in);
    std::filesystem::remove(stats);
    return {doc["fps"]["wall"].get<double>(), jpegs.load()};
}

void measure(benchmark::State& state, const std::vector<std::string>& extra, bool viewer)
{
    for (auto _ : state) {
        Run run;
        try {
            run = runDaemon(extra, viewer);
        } catch (const std::exception& e) {
            state.SkipWithError(e.what());
            return;
        }
        state.SetIterationTime(1.0 / run.fps);
        state.counters["fps_wall"] = run.fps;
        if (viewer)
            state.counters["viewer_jpegs"] = double(run.jpegs);
    }
    double load[3] = {0, 0, 0};
    if (::getloadavg(load, 3) > 0)
        state.counters["loadavg_1min"] = load[0];
}

} // namespace

int main(int argc, char** argv)
{
    runDaemon({}, false); // warms the LUT cache: both sides load the same LUT
    const std::string entry = "camheadd_frame_1024x512_one_web_viewer";
    benchmark::RegisterBenchmark((entry + "/ours").c_str(),
                                 [](benchmark::State& s) { measure(s, {"--http", "127.0.0.1:0"}, true); })
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1);
    benchmark::RegisterBenchmark((entry + "/baseline").c_str(),
                                 [](benchmark::State& s) {
                                     measure(s, {}, false);
                                     s.SetLabel("the same run without --http");
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseManualTime()
        ->Iterations(1);
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
