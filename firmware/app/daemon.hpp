// camheadd's run after bring-up: the stream, its outputs, the control socket and HTTP API
// answered between frames, and the stats --stats-json writes.
#pragma once

#include "daemon_cluster.hpp"
#include "log.hpp"
#include "options.hpp"

#include "camhead/calib/rig.hpp"
#include "camhead/control/commands.hpp"
#include "camhead/control/server.hpp"
#include "camhead/exposure/schedule.hpp"
#include "camhead/flow/flow_filter.hpp"
#include "camhead/image/image.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/pipeline/frame_sink.hpp"
#include "camhead/pipeline/streamer.hpp"
#include "camhead/platform/platform.hpp"
#include "camhead/service/notify.hpp"
#include "camhead/web/http_server.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace camhead::app {

// Everything a run knows. The control socket and HTTP answer through the command table
// (control::CommandHandlers, daemon_commands.cpp); statsJson() (daemon_stats.cpp) is what
// --stats-json writes and "stats" returns.
class Daemon final : private control::CommandHandlers {
public:
    Daemon(Options options, Log& log, platform::Platform& platform, pipeline::BringupReport& bringup);
    ~Daemon() override;
    Daemon(const Daemon&) = delete;
    Daemon& operator=(const Daemon&) = delete;

    // Streams until the frame count, an error or a stop signal, then prints the summary on
    // `out`; returns the exit code.
    int stream(FILE* out);
    // --stats-json F: the stats with the exposure series, and the series' chart next to F
    // (nothing without the flag).
    // The stats document of the run that ends with `exitCode` (its first error logged with it).
    Status writeStats(int exitCode);

private:
    using Json = nlohmann::json;
    using Sinks = std::vector<std::unique_ptr<pipeline::FrameSink>>;

    // The stream's steps (daemon.cpp), each logging what refuses it; an int is an exit
    // code, exitOk to go on.
    int fitLatitudes(const calib::Rig& rig, FILE* out);
    void warnOverBudget(const calib::Rig& rig);
    int startExposure(exposure::ControllerConfig& hdrConfig);
    int startControl();
    int startStreamer(FILE* out);
    int startFlow();
    int openSinks(Sinks& sinks);
    int frameLoop(Sinks& sinks);
    void serveRequests();
    void noteFrame();
    void logStreamEvents();
    bool writeOutputs(Sinks& sinks);
    void progress(bool tty);
    int finish(Sinks& sinks, int code);
    void printSummary(FILE* out);
    Status startHdrPairs(exposure::ControllerConfig config);
    void recordSeries();

    double wallSeconds() const;
    double virtualSeconds();
    double virtualFps() const;

    // Stats (daemon_stats.cpp).
    Json cameras();
    Json statsJson();
    void addHdrAndFlow(Json& out);
    Json seriesJson() const;
    Json frameEvent();

    // Pictures (daemon_pictures.cpp): flow pictures and the exposure chart.
    Status pushFlow();
    Status writeFlowPictures();
    Status writeExposureChart(const std::filesystem::path& path) const;

    // A cluster or a concentrator board (daemon_cluster.cpp, docs/tile-link.md).
    std::optional<cluster::Endpoint> openLink(ClusterRun& run, const std::string& endpointKey);
    int startCluster();
    pipeline::FrameSink* addTileSink(Sinks& sinks);
    int runConcentrator(FILE* out);
    Json tileLinkStats() const;

    // --http (daemon_web.cpp).
    Status startWeb();
    void publishStatic(const calib::Rig& rig);

    // The control commands (daemon_commands.cpp).
    Result<Json> status(const Json& request) override;
    Result<Json> stats(const Json& request) override;
    Result<Json> regs(const Json& request) override;
    Result<Json> regRead(const Json& request) override;
    Result<Json> regWrite(const Json& request) override;
    Result<Json> set(const Json& request) override;
    Result<Json> snapshot(const Json& request) override;
    Result<Json> readRegister(const Json& request, bool write);
    Result<std::string> writeSnapshot(const std::string& requested);

    Options options_;
    Log& log_;
    platform::Platform& platform_;
    pipeline::BringupReport& bringup_;
    std::unique_ptr<pipeline::Streamer> streamer_;
    std::string state_ = "starting";
    std::uint64_t frame_ = 0;
    std::chrono::steady_clock::time_point wallStart_ = std::chrono::steady_clock::now();
    hal::Nanos virtualStart_{0};
    hal::Nanos firstFrameDone_{0}, lastFrameDone_{0}; // virtual time each came out of the stitcher
    image::Image8 panorama_;
    std::vector<pipeline::ViewFrame> views_; // --view: each view's last frame
    std::unique_ptr<control::Server> server_;
    std::unique_ptr<web::Server> web_; // --http
    // Per frame, per rig camera: the exposure and gain set (the newest kSeriesFrames frames),
    // for --stats-json's "series" and its exposure chart.
    static constexpr std::size_t kSeriesFrames = 10000;
    std::deque<std::uint64_t> seriesFrames_;
    std::vector<std::deque<std::pair<double, double>>> series_; // (exposure us, gain)
    std::string aeSpec_;
    std::string hdrAe_;                    // with --hdr pairs: the --ae mode driving the loop
    exposure::ControllerConfig hdrConfig_; // with --hdr pairs: the pairs controller's config
    // --flow on: the filter over the panorama's grey, and where its pictures go.
    std::optional<flow::FlowFilter> flow_;
    std::vector<std::filesystem::path> flowDirs_; // every png:DIR output
    std::uint64_t flowWritten_ = 0;               // frame of the last flow pictures
    std::string exposureError_;                   // last exposure controller error logged
    // systemd (Type=notify): READY after the first panorama, WATCHDOG per frame, STATUS
    // about once a second, STOPPING on SIGTERM/SIGINT; no-ops outside systemd.
    service::Notifier notifier_ = service::Notifier::fromEnvironment();
    std::chrono::steady_clock::time_point lastStatus_{};
    std::unique_ptr<ClusterRun> cluster_; // a cluster or a concentrator board
    // --ae cluster: the streamer's controller while it is the one (a control "set ae" replaces it).
    RemoteExposure* remoteExposure() const;
};

} // namespace camhead::app
