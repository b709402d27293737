// camheadd's stream: the steps that start it, the frame loop, the end of the run and its
// summary.
#include "daemon.hpp"
#include "stop_signal.hpp"
#include "tonemap_names.hpp"

#include "camhead/budget/budget.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/pipeline/exposure.hpp"
#include "camhead/pipeline/exposure_modes.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <numbers>
#include <unistd.h>

namespace camhead::app {

namespace {

// <build dir>/lut-cache when camheadd runs from a build tree (build/firmware/app),
// else $XDG_CACHE_HOME/camhead/lut (~/.cache/camhead/lut).
std::filesystem::path defaultLutCache()
{
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec && exe.parent_path().filename() == "app" && exe.parent_path().parent_path().filename() == "firmware")
        return exe.parent_path().parent_path().parent_path() / "lut-cache";
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        return std::filesystem::path(xdg) / "camhead" / "lut";
    if (const char* home = std::getenv("HOME"); home && *home)
        return std::filesystem::path(home) / ".cache" / "camhead" / "lut";
    return "lut-cache";
}

const char* projectionText(lut::GridType projection)
{
    return projection == lut::GridType::cpd        ? "constant-pixel-density"
           : projection == lut::GridType::cylinder ? "cylindrical"
                                                   : "equirectangular";
}

} // namespace

Daemon::Daemon(Options options, Log& log, platform::Platform& platform, pipeline::BringupReport& bringup)
    : options_(std::move(options)), log_(log), platform_(platform), bringup_(bringup)
{
}

Daemon::~Daemon() = default;

double Daemon::wallSeconds() const
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart_).count();
}

double Daemon::virtualSeconds() { return double((platform_.clock().now() - virtualStart_).count()) / 1e9; }

// Frames per second of virtual time between the first and the last panorama (the first
// frame was already being exposed when streaming started, so frames / virtualSeconds()
// would overstate the rate); 0 before the second frame.
double Daemon::virtualFps() const
{
    const auto span = lastFrameDone_ - firstFrameDone_;
    return frame_ >= 2 && span.count() > 0 ? double(frame_ - 1) * 1e9 / double(span.count()) : 0.0;
}

int Daemon::stream(FILE* out)
{
    if (platform_.board().role == board::Role::concentrator)
        return runConcentrator(out);
    auto rig = calib::loadRig(platform_.board().rig, calib::RigFormat::camhead);
    if (!rig) {
        log_.error("rig", "rig: " + rig.error().describe());
        return exitFailed;
    }
    const calib::Rig rigCopy = *rig; // for the web page's /api/rig
    if (const int code = fitLatitudes(*rig, out); code != exitOk)
        return code;
    warnOverBudget(*rig);
    streamer_ = std::make_unique<pipeline::Streamer>(platform_, bringup_, std::move(*rig));
    exposure::ControllerConfig hdrConfig = options_.hdr;
    if (const int code = startExposure(hdrConfig); code != exitOk)
        return code;
    if (const int code = startControl(); code != exitOk)
        return code;
    if (!options_.http.empty())
        if (auto s = startWeb(); !s) {
            log_.error("http", s.error().message());
            return exitFailed;
        }
    if (const int code = startStreamer(out); code != exitOk)
        return code;
    if (web_)
        publishStatic(rigCopy);
    if (options_.stream.hdr)
        if (auto s = startHdrPairs(hdrConfig); !s) {
            log_.error("hdr", s.error().message());
            return exitFailed;
        }
    if (const int code = startFlow(); code != exitOk)
        return code;
    if (const int code = startCluster(); code != exitOk)
        return code;
    Sinks sinks;
    if (const int code = openSinks(sinks); code != exitOk)
        return code;
    addTileSink(sinks);
    int code = finish(sinks, frameLoop(sinks));
    printSummary(out);
    if (code == exitOk)
        for (const auto& c : streamer_->cameraStatus())
            if (c.state != pipeline::CameraState::up)
                code = exitDegraded;
    return code;
}

// --lat-range auto: the band every camera of the rig sees (up or not, so that it stays put
// when a sensor drops out), from the camera models, fitted to the rows.
int Daemon::fitLatitudes(const calib::Rig& rig, FILE* out)
{
    if (!options_.latAuto)
        return exitOk;
    const auto& sc = options_.stream;
    auto band = lut::autoLatitudes(rig, lut::PanoramaGrid::defaults(sc.projection, sc.width, sc.height));
    if (!band) {
        log_.error("lat-range", "--lat-range auto: " + band.error().message() + "; give --lat-range MIN,MAX");
        return band.error().code() == Errc::invalid_argument ? exitUsage : exitFailed;
    }
    options_.stream.latitudes = *band;
    std::fprintf(out, "Latitude range (auto, from rig %s): %.3f to %.3f degrees\n", rig.name.c_str(),
                 band->min * 180 / std::numbers::pi, band->max * 180 / std::numbers::pi);
    log_.info("lat-range", "auto: " + std::to_string(band->min * 180 / std::numbers::pi) + " to " +
                               std::to_string(band->max * 180 / std::numbers::pi) + " degrees");
    return exitOk;
}

// Names a mode whose DDR traffic the board's memory cannot carry (camhead_budget; boards
// without memory.ddr, the emulated ones, are not checked). It still starts: on a board the
// receivers then report OVERFLOW and frames drop, and this line says why.
void Daemon::warnOverBudget(const calib::Rig& rig)
{
    budget::Mode mode;
    mode.width = options_.stream.width;
    mode.height = options_.stream.height;
    mode.k = options_.stream.k;
    const bool hdmi = std::any_of(options_.outputs.begin(), options_.outputs.end(),
                                  [](const std::string& spec) { return spec.starts_with("hdmi"); });
    if (!hdmi)
        mode.displayWidth = mode.displayHeight = 0; // else the largest display the budget assumes
    auto report = budget::compute(platform_.board(), rig, platform_.design(), mode);
    if (!report) {
        log_.warn("budget", report.error().message());
        return;
    }
    if (!report->fits)
        log_.warn("budget_exceeded", budget::summary(*report) + " (details: camhead-diag --board " +
                                         platform_.board().file.string() + " budget --size " +
                                         std::to_string(mode.width) + "x" + std::to_string(mode.height) + " --k " +
                                         std::to_string(mode.k) + (hdmi ? "" : " --display none") + ")");
}

// --ae's controller; with --hdr pairs also the mode that drives the pairs controller
// (`hdrConfig`), started once the LUT is in.
int Daemon::startExposure(exposure::ControllerConfig& hdrConfig)
{
    if (options_.ae == "cluster") { // exposure control across boards (daemon_cluster.cpp)
        if (platform_.board().role != board::Role::cluster) {
            log_.error("ae", "--ae cluster: only a cluster board's (role cluster); this board's role is " +
                                 std::string(board::roleName(platform_.board().role)));
            return exitUsage;
        }
        if (options_.stream.hdr) {
            log_.error("hdr", "--hdr pairs with --ae cluster: HDR classes across boards are not supported yet");
            return exitUsage;
        }
        auto remote = std::make_unique<RemoteExposure>(log_);
        aeSpec_ = hdrAe_ = options_.ae;
        streamer_->setExposureController(std::move(remote));
        return exitOk;
    }
    auto controller = pipeline::makeExposureController(options_.ae);
    if (!controller) {
        log_.error("ae", "--ae: " + controller.error().message());
        return exitUsage;
    }
    aeSpec_ = options_.ae;
    streamer_->setExposureController(std::move(*controller));
    hdrAe_ = options_.ae;
    if (options_.stream.hdr)
        if (auto s = exposure::parseAeMode(options_.ae, hdrConfig); !s) {
            log_.error("hdr", "--hdr pairs needs --ae on, global or fixed:US, got --ae " + options_.ae);
            return exitUsage;
        }
    return exitOk;
}

// --control: the socket, its group, who may write (the command table's write commands).
int Daemon::startControl()
{
    if (options_.control.empty())
        return exitOk;
    control::ServerLimits limits;
    limits.idleTimeout = std::chrono::milliseconds(std::llround(options_.controlIdleTimeout * 1000.0));
    control::ServerAccess access;
    if (!options_.controlGroup.empty()) {
        auto gid = control::lookupGroup(options_.controlGroup); // checked before bring-up too
        if (!gid) {
            log_.error("control", "--control-group " + gid.error().message());
            return exitUsage;
        }
        access.group = *gid;
    }
    access.writeCommands = control::writeCommands();
    access.allowWrite = options_.controlAllowWrite;
    for (const unsigned uid : options_.controlWriteUids)
        access.writeUids.push_back(uid_t(uid));
    access.writeHint = options_.controlAllowWrite ? " (not in --control-write-uid)"
                                                  : " (camheadd allows it with --control-allow-write)";
    access.log = [this](const std::string& text) { log_.info("control", text); };
    auto server = control::Server::listen(options_.control, control::commandHandler(*this), limits, std::move(access));
    if (!server) {
        log_.error("control", server.error().message());
        return exitFailed;
    }
    server_ = std::move(*server);
    log_.info("control", "control socket " + options_.control);
    return exitOk;
}

// The LUT (from the cache or built), the sensors streaming; the line that says what.
int Daemon::startStreamer(FILE* out)
{
    if (!options_.noLutCache)
        options_.stream.lutCache = options_.lutCache.empty() ? defaultLutCache() : std::filesystem::path(options_.lutCache);
    if (auto s = streamer_->start(options_.stream); !s) {
        log_.error("start", "streaming refused: " + s.error().describe());
        return exitFailed;
    }
    const auto& cfg = options_.stream;
    std::fprintf(out,
                 "\nStreaming %dx%d %s panoramas, blend %s, K=%d; LUT %zu bytes (%.2f B/px), "
                 "%llu uncovered pixels\n",
                 cfg.width, cfg.height, projectionText(cfg.projection), pipeline::blendName(cfg).c_str(),
                 cfg.k, streamer_->lutBytes(), double(streamer_->lutBytes()) / (double(cfg.width) * cfg.height),
                 static_cast<unsigned long long>(streamer_->lutStats().uncoveredPixels));
    log_.info("lut", "LUT " + streamer_->lutSource());
    // Each view is one more LUT job a frame: its pixels are the stitcher's added time.
    const double panoramaPixels = double(cfg.width) * double(cfg.height);
    double viewPixels = 0;
    for (const auto& view : cfg.views) {
        viewPixels += double(view.width) * double(view.height);
        std::fprintf(out, "View %s: %dx%d rectilinear, yaw %.2f pitch %.2f hfov %.2f deg\n", view.name.c_str(),
                     view.width, view.height, view.yaw * 180 / std::numbers::pi, view.pitch * 180 / std::numbers::pi,
                     view.hfov * 180 / std::numbers::pi);
    }
    if (!cfg.views.empty())
        std::fprintf(out, "Stitcher jobs a frame: %zu (panorama + views), %.0f output pixels (+%.1f %% over the panorama)\n",
                     cfg.views.size() + 1, panoramaPixels + viewPixels, 100 * viewPixels / panoramaPixels);
    views_.assign(cfg.views.size(), {});
    for (std::size_t v = 0; v < cfg.views.size(); ++v)
        views_[v].name = cfg.views[v].name;
    return exitOk;
}

// --flow on: the filter over the panorama, its pictures into every png:DIR.
int Daemon::startFlow()
{
    if (!options_.flow)
        return exitOk;
    auto filter = flow::FlowFilter::create(options_.stream.width, options_.stream.height, flow::Params::forMaxflow(4, 3));
    if (!filter) {
        log_.error("flow", "--flow on: " + filter.error().message());
        return exitFailed;
    }
    flow_.emplace(std::move(*filter));
    for (const auto& spec : options_.outputs)
        if (spec.rfind("png:", 0) == 0)
            flowDirs_.emplace_back(spec.substr(4));
    return exitOk;
}

int Daemon::openSinks(Sinks& sinks)
{
    pipeline::SinkOptions sinkOptions;
    sinkOptions.snapshotEvery = options_.snapshotEvery;
    sinkOptions.note = [this](const std::string& text) { log_.info("output", text); };
    const double fps = streamer_ && streamer_->framePeriod().count() > 0
                           ? 1e9 / double(streamer_->framePeriod().count())
                           : 30.0;
    for (const auto& spec : options_.outputs) {
        auto sink = pipeline::makeSink(spec, sinkOptions);
        if (!sink) {
            log_.error("output", sink.error().message());
            return exitUsage;
        }
        if (auto s = (*sink)->open(options_.stream.width, options_.stream.height, fps); !s) {
            log_.error("output", s.error().message());
            return exitFailed;
        }
        sinks.push_back(std::move(*sink));
    }
    return exitOk;
}

// Frames until the count, an error or a stop signal; the exit code so far.
int Daemon::frameLoop(Sinks& sinks)
{
    const bool tty = isatty(STDERR_FILENO) && !log_.json();
    state_ = "streaming";
    wallStart_ = std::chrono::steady_clock::now();
    virtualStart_ = platform_.clock().now();
    int code = exitOk;
    // Whatever throws in a frame (a handler, a sink, an allocation), the run still ends
    // below: sensors to standby, outputs closed, stats written, the socket removed.
    try {
        while ((options_.frames < 0 || frame_ < std::uint64_t(options_.frames)) && !stopSignal()) {
            serveRequests();
            if (auto s = streamer_->frame(panorama_); !s) {
                log_.error("frame", "frame " + std::to_string(frame_ + 1) + ": " + s.error().describe());
                code = exitFailed;
                break;
            }
            noteFrame();
            logStreamEvents();
            if (web_) {
                web_->publishFrame(panorama_, frame_); // copied only while someone watches
                if (web_->counters().eventClients > 0)
                    web_->publishEvent(frameEvent());
            }
            if (!writeOutputs(sinks)) {
                code = exitFailed;
                break;
            }
            progress(tty);
        }
    } catch (const std::exception& e) {
        log_.error("frame", "frame " + std::to_string(frame_ + 1) + ": " + e.what());
        code = exitFailed;
    }
    if (tty)
        std::fprintf(stderr, "\r%60s\r", "");
    return code;
}

// The control socket's and the HTTP API's requests, answered between frames.
void Daemon::serveRequests()
{
    if (server_) {
        try { // answerLine catches every request's exception; this is the last line of defence
            if (auto s = server_->poll(std::chrono::milliseconds(0)); !s)
                log_.warn("control", s.error().message());
        } catch (const std::exception& e) {
            log_.error("control", std::string("control socket: ") + e.what());
        }
    }
    if (web_)
        web_->poll(); // answerLine catches what a request throws
}

// A panorama is out: the count, the series, its time, and systemd told.
void Daemon::noteFrame()
{
    ++frame_;
    recordSeries();
    lastFrameDone_ = platform_.clock().now();
    if (frame_ == 1) {
        firstFrameDone_ = lastFrameDone_;
        notifier_.ready();
    }
    notifier_.watchdog();
    if (const auto now = std::chrono::steady_clock::now(); now - lastStatus_ >= std::chrono::seconds(1)) {
        lastStatus_ = now;
        const double wall = wallSeconds();
        char text[96];
        std::snprintf(text, sizeof text, "streaming: %llu frames, %.2f fps", static_cast<unsigned long long>(frame_),
                      wall > 0 ? double(frame_) / wall : 0.0);
        notifier_.status(text);
    }
}

// The streamer's health events, and a new error of the exposure controller.
void Daemon::logStreamEvents()
{
    for (auto& event : streamer_->takeEvents())
        log_.warn(event.first, event.second);
    // The exposure interface has no error path: its controller keeps the last error.
    if (auto* pe = dynamic_cast<const exposure::PipelineExposure*>(streamer_->exposureController()))
        if (pe->lastError() != exposureError_) {
            exposureError_ = pe->lastError();
            if (!exposureError_.empty())
                log_.warn("exposure", "exposure " + pe->spec() + ": " + exposureError_);
        }
}

// The panorama to every sink, the camera frames to the sinks that want them, the flow
// filter fed; false when one of them failed (each is logged).
bool Daemon::writeOutputs(Sinks& sinks)
{
    bool sinkFailed = false;
    for (auto& sink : sinks)
        if (auto s = sink->write(panorama_, frame_); !s) {
            log_.error("output", s.error().message());
            sinkFailed = true;
        }
    // The views, from their own framebuffers, to every sink (those without views ignore them).
    if (!views_.empty()) {
        bool copied = true;
        for (std::size_t v = 0; v < views_.size() && copied; ++v)
            if (auto s = streamer_->viewFrame(v, views_[v].frame); !s) {
                log_.error("output", "view " + views_[v].name + ": " + s.error().message());
                sinkFailed = copied = false;
            }
        for (auto& sink : sinks)
            if (copied)
                if (auto s = sink->writeViews(views_, frame_); !s) {
                    log_.error("output", s.error().message());
                    sinkFailed = true;
                }
    }
    // Sinks of the camera frames (raw:DIR): the sources are gathered once, if wanted.
    std::optional<Result<pipeline::SourceFrames>> sources;
    for (auto& sink : sinks) {
        if (!sink->wantsSources(frame_))
            continue;
        if (!sources)
            sources = streamer_->lastSources();
        auto s = *sources ? sink->writeSources(**sources) : Status(fail(Error((*sources).error()).context(sink->spec())));
        if (!s) {
            log_.error("output", s.error().message()); // the sink names itself
            sinkFailed = true;
        }
    }
    if (flow_) {
        auto s = pushFlow();
        if (s && options_.snapshotEvery > 0 && frame_ % std::uint64_t(options_.snapshotEvery) == 0)
            s = writeFlowPictures();
        if (!s) {
            log_.error("flow", "frame " + std::to_string(frame_) + ": " + s.error().message());
            sinkFailed = true;
        }
    }
    return !sinkFailed;
}

void Daemon::progress(bool tty)
{
    if (!tty)
        return;
    const double wall = wallSeconds();
    if (options_.frames > 0)
        std::fprintf(stderr, "\rframe %llu/%ld  %.2f fps wall  %.1f s  ", static_cast<unsigned long long>(frame_),
                     options_.frames, wall > 0 ? double(frame_) / wall : 0.0, wall);
    else
        std::fprintf(stderr, "\rframe %llu  %.2f fps wall  %.1f s  ", static_cast<unsigned long long>(frame_),
                     wall > 0 ? double(frame_) / wall : 0.0, wall);
    std::fflush(stderr);
}

// The end of the stream: the web streams ended, sensors to standby, outputs closed, the
// last flow pictures; `code` is the loop's exit code, returned with what failed here.
int Daemon::finish(Sinks& sinks, int code)
{
    state_ = "stopping";
    if (web_)
        web_->finish(); // streams end, waiting requests are told
    if (const int signo = stopSignal()) {
        notifier_.stopping();
        log_.info("signal", std::string("stopping on ") + stopSignalName(signo) + " after frame " +
                                std::to_string(frame_));
        code = exitStopped;
    }
    if (auto s = streamer_->stop(); !s) {
        log_.error("stop", "sensors to standby: " + s.error().describe());
        code = exitFailed;
    } else {
        log_.info("stop", "sensors in standby");
    }
    for (auto& sink : sinks)
        if (auto s = sink->close(); !s) {
            log_.error("output", s.error().message());
            code = exitFailed;
        }
    if (frame_ > 0) // the last frame's flow, like the png sink's last panorama
        if (auto s = writeFlowPictures(); !s) {
            log_.error("flow", s.error().message());
            code = exitFailed;
        }
    return code;
}

void Daemon::printSummary(FILE* out)
{
    const double wall = wallSeconds(), virt = virtualSeconds();
    std::fprintf(out, "\nStart steps:                  %12s %12s\n", platform_.emulated() ? "virtual ms" : "clock ms",
                 "wall ms");
    for (const std::vector<pipeline::StepTiming>* list : {&std::as_const(bringup_.steps), &streamer_->steps()})
        for (const auto& step : *list)
            std::fprintf(out, "  %-28s %12.3f %12.1f\n", step.step.c_str(), millis(step.duration), millis(step.wall));
    std::fprintf(out, "\nCameras:\n  %-5s %-7s %12s %7s %7s %7s\n", "slot", "state", "exposure us", "gain", "frames",
                 "errors");
    for (const auto& c : streamer_->cameraStatus())
        std::fprintf(out, "  %-5d %-7s %12.1f %7.3f %7u %7llu\n", c.slot, pipeline::cameraStateName(c.state),
                     c.exposureUs, c.gain, c.frames, static_cast<unsigned long long>(c.errors));
    std::fprintf(out, "\nHealth:\n");
    if (streamer_->health().empty())
        std::fprintf(out, "  no events\n");
    for (const auto& [event, n] : streamer_->health())
        std::fprintf(out, "  %-28s %llu\n", event.c_str(), static_cast<unsigned long long>(n));
    std::fprintf(out, "  %-28s %.4f\n", "coverage", streamer_->coverage());
    std::fprintf(out, "\ncamheadd: %llu frames in %.2f s wall (%.2f fps), %.3f s virtual (%.2f fps)\n",
                 static_cast<unsigned long long>(frame_), wall, wall > 0 ? double(frame_) / wall : 0.0, virt,
                 virtualFps());
    std::fflush(out);
}

// --hdr pairs (and "set" of hdr_ratio): the classes come from the LUT's overlaps, so the
// pairs controller takes over from the --ae one once the LUT is built (from frame 2).
Status Daemon::startHdrPairs(exposure::ControllerConfig config)
{
    auto lut = streamer_->lut();
    if (!lut)
        return fail(Error(lut.error()).context("--hdr pairs: "));
    exposure::ClassAssignment assignment;
    auto pairs = exposure::makeHdrPairsController(config, *lut, &assignment);
    if (!pairs)
        return fail(pairs.error());
    // The LUT holds the cameras that are up (slot order); the controller
    // takes one class per rig camera, so cameras that are down get one too
    // (their requests are ignored).
    std::vector<exposure::ExposureClass> classes;
    std::size_t next = 0;
    for (const auto& c : streamer_->cameraStatus())
        classes.push_back(c.state == pipeline::CameraState::up && next < assignment.classes.size()
                              ? assignment.classes[next++]
                              : exposure::ExposureClass::long_);
    config.hdr = exposure::HdrMode::pairs;
    aeSpec_ = hdrAe_ + " hdr " + (*pairs)->spec();
    streamer_->setExposureController(
        std::make_unique<exposure::PipelineExposure>(config, (*pairs)->spec(), std::move(classes)));
    hdrConfig_ = config;
    log_.info("hdr", "HDR pairs: " + assignment.describe() + ", tonemap " +
                         std::string(tonemapName(streamer_->config().tonemap)));
    return ok();
}

void Daemon::recordSeries()
{
    if (!streamer_) // a concentrator: no cameras of its own
        return;
    const auto cams = streamer_->cameraStatus();
    series_.resize(cams.size());
    seriesFrames_.push_back(frame_);
    for (std::size_t i = 0; i < cams.size(); ++i)
        series_[i].emplace_back(cams[i].exposureUs, cams[i].gain);
    if (seriesFrames_.size() > kSeriesFrames) {
        seriesFrames_.pop_front();
        for (auto& s : series_)
            s.pop_front();
    }
}

} // namespace camhead::app
