// camheadd as a cluster or a concentrator of a multi-board head (issue #22, docs/tile-link.md).
//
// A cluster streams as a single board does (its cameras, its stitcher, its own outputs if any)
// and, after each frame, computes its share of the partition's panorama from the frames its
// cameras delivered (lut::stitchBoard over its board LUT: the interior pixels it owns, final,
// and partial sums for the border band) and sends it over the tile link. A concentrator has
// no cameras: it listens, assembles the clusters' tiles per frame number and feeds the
// assembled panorama to the usual outputs.
#include "daemon.hpp"

#include "camhead/cluster/tile_link.hpp"
#include "camhead/lut/partition.hpp"
#include "stop_signal.hpp"

#include <chrono>
#include <csignal>

namespace camhead::app {

namespace {

constexpr std::uint64_t kPtpCheckFrames = 30; // about a second at 30 fps

// The PTP offset now: good (within the bound, a master present) or reported. Logged when the
// verdict changes, so a board that stays beyond its bound is said once, not every second.
void checkPtp(ClusterRun& run, Log& log)
{
    if (!run.ptp)
        return;
    ++run.ptpChecks;
    auto status = cluster::readTimeStatus(*run.ptp);
    std::string verdict = "ok";
    if (!status) {
        ++run.ptpUnread;
        verdict = status.error().message();
    } else {
        run.ptpOffsetNs = status->masterOffsetNs;
        if (auto s = cluster::checkOffset(*status, *run.ptp); !s) {
            ++run.ptpBeyond;
            verdict = s.error().message();
        }
    }
    run.ptpGood = verdict == "ok";
    if (verdict != run.ptpState) {
        if (run.ptpGood)
            log.info("ptp", "offset " + std::to_string(run.ptpOffsetNs) + " ns from the master: tiles carry PTP time");
        else
            log.warn("ptp", verdict + ": not accepted as PTP time (tiles carry the board's own clock)");
    }
    run.ptpState = verdict;
}

// frame_sync "ptp": ptp4l's and phc2sys's config files written, then the first offset check.
bool startPtp(ClusterRun& run, const board::Board& desc, Log& log)
{
    if (!desc.ptp)
        return true;
    run.ptp = desc.ptp;
    auto files = cluster::writePtpConfig(*desc.ptp, desc.name);
    if (!files) {
        log.error("ptp", files.error().describe());
        return false;
    }
    log.info("ptp", "wrote " + files->ptp4l.string() + " and " + files->phc2sys.string() + " (run: " +
                        files->commands.string() + ")");
    checkPtp(run, log);
    return true;
}

// The cluster's share of every frame, to the concentrator. A link that is down is said once
// (and counted); the cluster streams on and connects again at the next frame.
class TileSink final : public pipeline::FrameSink {
public:
    TileSink(ClusterRun& run, Log& log, platform::Platform& platform) : run_(run), log_(log), platform_(platform) {}
    Status open(int, int, double) override { return ok(); }
    Status write(const image::Image8&, std::uint64_t) override { return ok(); }
    Status close() override
    {
        run_.link->close(); // a bye: the concentrator does not count the end as a loss
        return ok();
    }
    const std::string& spec() const override { return spec_; }
    bool wantsSources(std::uint64_t) const override { return true; }

    Status writeSources(const pipeline::SourceFrames& sources) override
    {
        const auto& board = run_.partition.boards[std::size_t(run_.board)];
        if (sources.cameras.size() != board.cameras) {
            ++run_.tilesUnsent;
            if (!camerasWarned_)
                log_.warn("tile_link", "frame " + std::to_string(sources.index) + ": " +
                                           std::to_string(sources.cameras.size()) + " of the board's " +
                                           std::to_string(board.cameras) +
                                           " cameras stitched: no tile sent (the concentrator counts it late)");
            camerasWarned_ = true;
            return ok();
        }
        std::vector<lut::SourceFrame> frames;
        for (const auto& c : sources.cameras)
            frames.push_back({c.width, c.height, std::uint32_t(c.stride), c.rgb48});
        lut::StitchParams params;
        params.black = sources.black;
        params.bits = int(sources.bits);
        auto tile = lut::stitchBoard(*board.lut, board.region, run_.partition.width, frames, params);
        if (!tile)
            return fail(Error(tile.error()).context(spec_ + ": "));
        if (run_.ptp && sources.index % kPtpCheckFrames == 0)
            checkPtp(run_, log_);
        const auto now = run_.ptpGood ? cluster::ptpTimeNs() : std::uint64_t(platform_.clock().now().count());
        if (auto s = run_.link->sendTile(sources.index, now, *tile); !s) {
            ++run_.tilesUnsent;
            if (run_.linkWasUp || !downWarned_) {
                ++run_.linkDowns;
                log_.warn("tile_link", "frame " + std::to_string(sources.index) + ": link to " + run_.endpoint +
                                           " down: " + s.error().message() +
                                           " (streaming on, connecting again each frame)");
            }
            run_.linkWasUp = false;
            downWarned_ = true;
            return ok();
        }
        if (!run_.linkWasUp)
            log_.info("tile_link", "link to " + run_.endpoint + " up: frame " + std::to_string(sources.index) +
                                       " is the concentrator's frame " + std::to_string(run_.link->lastFrame()));
        run_.linkWasUp = true;
        ++run_.tilesSent;
        return ok();
    }

private:
    ClusterRun& run_;
    Log& log_;
    platform::Platform& platform_;
    std::string spec_ = "tile-link";
    bool camerasWarned_ = false, downWarned_ = false;
};

std::string exposureText(const cluster::ExposureCommand& e)
{
    char text[64];
    std::snprintf(text, sizeof text, "%.1f us, gain %.3f", e.exposureUs, e.gain);
    return text;
}

// The concentrator's decision over every board's cameras (its own --ae, e.g. global): the
// cameras in board order (board 0's, then board 1's ...: the partitioned rig's order), a board
// that did not report with its cameras down (skipped, as a single board skips a camera
// without statistics); the sensors' control delay the longest any board reported.
std::vector<std::vector<cluster::ExposureCommand>> decideExposure(ClusterRun& run, std::uint64_t frame,
                                                                  const std::vector<std::optional<cluster::StatsReport>>& boards)
{
    std::vector<pipeline::CameraFrameStats> all;
    int delay = 0;
    for (std::size_t b = 0; b < run.partition.boards.size(); ++b) {
        for (std::size_t c = 0; c < run.partition.boards[b].cameras; ++c) {
            pipeline::CameraFrameStats st;
            st.slot = int(all.size());
            if (boards[b]) {
                const auto& r = boards[b]->cameras[c];
                st.up = r.up;
                st.statsValid = r.valid;
                st.mean = r.mean;
                st.clipHigh = r.clipHigh;
                st.clipLow = r.clipLow;
                st.histogram = r.histogram;
                st.exposureUs = r.exposureUs;
                st.gain = r.gain;
            }
            all.push_back(st);
        }
        if (boards[b])
            delay = std::max(delay, int(boards[b]->controlDelay));
    }
    // Only ever raised: a board that misses a frame (or reports every camera down) must not
    // lower it for a frame, since each change restarts the controller's loop for all cameras.
    delay = std::max(delay, run.exposureDelay);
    if (delay != run.exposureDelay) { // as a streamer says it before its first update
        run.exposure->setControlDelay(delay);
        if (run.exposureDelay < 0) {
            std::vector<pipeline::CameraFrameStats> none(all.size());
            for (std::size_t i = 0; i < none.size(); ++i)
                none[i].slot = int(i);
            (void)run.exposure->update(0, none); // the first frame's exposure, as a single board
        }
        run.exposureDelay = delay;
    }
    const auto requests = run.exposure->update(frame, all);
    std::vector<std::vector<cluster::ExposureCommand>> out(run.partition.boards.size());
    std::size_t i = 0;
    for (std::size_t b = 0; b < out.size(); ++b)
        for (std::size_t c = 0; c < run.partition.boards[b].cameras && i < requests.size(); ++c, ++i)
            out[b].push_back({requests[i].exposureUs, requests[i].gain});
    run.exposureFrame = frame + 1;
    run.exposureLast = out;
    return out;
}

std::string mbps(double bytesPerS)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.3f MB/s", bytesPerS / 1e6);
    return text;
}

} // namespace

RemoteExposure::RemoteExposure(Log& log) : log_(log)
{
    if (auto made = pipeline::makeExposureController("global"))
        initial_ = std::move(*made);
}

std::vector<pipeline::ExposureRequest> RemoteExposure::update(std::uint64_t frame,
                                                              std::span<const pipeline::CameraFrameStats> cameras)
{
    if (last_.size() != cameras.size()) {
        if (initial_) {
            initial_->setControlDelay(delay_);
            last_ = initial_->update(0, cameras);
        }
        last_.resize(cameras.size(), pipeline::ExposureRequest{10000, 1});
    }
    if (frame == 0 || !link_)
        return last_;
    // The board's cameras by rig slot (a camera the streamer does not have: down).
    cluster::StatsReport report;
    report.controlDelay = std::uint32_t(std::clamp(delay_, 0, int(cluster::kMaxControlDelay)));
    report.cameras.resize(cameras_);
    for (const auto& c : cameras) {
        if (c.slot < 0 || std::size_t(c.slot) >= cameras_ || !c.up)
            continue;
        auto& st = report.cameras[std::size_t(c.slot)];
        st.up = true;
        st.valid = c.statsValid;
        st.mean = std::clamp(c.mean, 0.0, 1023.0);
        st.clipHigh = c.clipHigh;
        st.clipLow = c.clipLow;
        st.histogram = c.histogram;
        st.exposureUs = std::clamp(c.exposureUs, 0.0, cluster::kMaxCommandExposureUs);
        st.gain = std::clamp(c.gain, 0.0, cluster::kMaxCommandGain);
    }
    auto answer = link_->exchangeStats(frame, report, kAnswerTimeoutMs);
    if (!answer) {
        ++kept_;
        if (!keepingSaid_)
            log_.warn("exposure", "frame " + std::to_string(frame) + ": no exposure from the concentrator (" +
                                      answer.error().message() + "): keeping the last one (" +
                                      exposureText({last_.empty() ? 0 : last_[0].exposureUs,
                                                    last_.empty() ? 1 : last_[0].gain}) +
                                      (last_.size() > 1 ? " on camera 0" : "") + "); said once until it answers");
        keepingSaid_ = true;
        return last_;
    }
    if (keepingSaid_)
        log_.info("exposure", "frame " + std::to_string(frame) + ": exposure from the concentrator again");
    keepingSaid_ = false;
    ++answers_;
    for (std::size_t c = 0; c < last_.size(); ++c)
        if (cameras[c].slot >= 0 && std::size_t(cameras[c].slot) < answer->size())
            last_[c] = {(*answer)[std::size_t(cameras[c].slot)].exposureUs, (*answer)[std::size_t(cameras[c].slot)].gain};
    return last_;
}

RemoteExposure* Daemon::remoteExposure() const
{
    return streamer_ ? dynamic_cast<RemoteExposure*>(streamer_->exposureController()) : nullptr;
}

// The link's endpoint (--tile-link or the board file's) and the partition (a cluster keeps its
// board LUT); nothing when either is refused (logged: a usage error).
std::optional<cluster::Endpoint> Daemon::openLink(ClusterRun& run, const std::string& endpointKey)
{
    const auto& desc = platform_.board();
    run.bandwidth = desc.link->bandwidthBytesPerS;
    run.endpoint = options_.tileLink.empty() ? desc.link->endpoint : options_.tileLink;
    auto endpoint = cluster::parseEndpoint(run.endpoint);
    if (!endpoint) {
        log_.error("tile_link", endpointKey + endpoint.error().message());
        return std::nullopt;
    }
    auto partition = cluster::loadPartitionInfo(desc.link->partition, run.board);
    if (!partition) {
        log_.error("tile_link", "link.partition: " + partition.error().describe());
        return std::nullopt;
    }
    run.partition = std::move(*partition);
    return *endpoint;
}

static cluster::ConcentratorConfig concentratorConfig(const cluster::Endpoint& endpoint, const ClusterRun& run,
                                                      const board::Board& desc)
{
    cluster::ConcentratorConfig config{endpoint, run.bandwidth, std::uint64_t(desc.link->lateFrames),
                                       desc.link->lateMinS};
    if (desc.ptp)
        config.ptpMaxOffsetNs = desc.ptp->maxOffsetNs; // a cluster's hello beyond it is reported
    return config;
}

// A cluster board: its partition and board LUT checked against its rig, its link's need
// against the modelled bandwidth (a mode that does not fit is refused: exit 2), and the link.
int Daemon::startCluster()
{
    const auto& desc = platform_.board();
    if (desc.role != board::Role::cluster)
        return exitOk;
    auto run = std::make_unique<ClusterRun>();
    run->board = desc.link->board;
    auto endpoint = openLink(*run, "link.concentrator: ");
    if (!endpoint)
        return exitUsage;
    if (std::size_t(run->board) >= run->partition.boards.size()) {
        log_.error("tile_link", "link.board " + std::to_string(run->board) + ": the partition has " +
                                    std::to_string(run->partition.boards.size()) + " boards");
        return exitUsage;
    }
    const auto& mine = run->partition.boards[std::size_t(run->board)];
    const auto rig = streamer_->lut(); // the cameras the streamer stitches, in slot order
    if (!rig) {
        log_.error("tile_link", rig.error().describe());
        return exitFailed;
    }
    bool same = rig->cameras.size() == mine.lut->cameras.size();
    for (std::size_t c = 0; same && c < rig->cameras.size(); ++c)
        same = rig->cameras[c].id == mine.lut->cameras[c].id && rig->cameras[c].width == mine.lut->cameras[c].width &&
               rig->cameras[c].height == mine.lut->cameras[c].height;
    if (!same) {
        std::string ids;
        for (const auto& c : mine.lut->cameras)
            ids += (ids.empty() ? "" : ", ") + c.id;
        log_.error("tile_link", "board " + std::to_string(run->board) + " of partition " +
                                    desc.link->partition.string() + " has cameras " + ids +
                                    "; the board's rig streams others (or not all of them)");
        return exitUsage;
    }
    const double period = double(streamer_->framePeriod().count());
    const double fps = period > 0 ? 1e9 / period : 30.0;
    run->need = double(run->partition.tileBytes(std::size_t(run->board))) * fps;
    const std::string needText = "tiles of " + std::to_string(run->partition.tileBytes(std::size_t(run->board))) +
                                 " bytes a frame at " + std::to_string(fps).substr(0, 6) + " fps: " +
                                 cluster::bandwidthText(run->need, run->bandwidth);
    if (run->need > run->bandwidth) {
        log_.error("tile_link", "this mode does not fit the link: " + needText +
                                    " (a smaller panorama, fewer border pixels or a faster link)");
        return exitUsage;
    }
    log_.info("tile_link", "cluster board " + std::to_string(run->board) + " of " +
                               std::to_string(run->partition.boards.size()) + ", " + needText);
    if (!startPtp(*run, desc, log_))
        return exitFailed;
    cluster::Hello hello{run->partition.calibrationHash, mine.lutEntriesCrc,
                         run->ptp && run->ptpChecks > run->ptpUnread ? cluster::encodePtpOffset(run->ptpOffsetNs) : 0,
                         std::uint64_t(period > 0 ? period : 1e9 / 30), remoteExposure() ? cluster::kHelloSendsStats : 0u};
    run->link = std::make_unique<cluster::ClusterLink>(*endpoint, std::uint16_t(run->board),
                                                       std::uint16_t(run->partition.boards.size()), hello);
    if (auto* remote = remoteExposure()) {
        remote->attach(run->link.get(), mine.cameras);
        log_.info("exposure", "--ae cluster: the concentrator decides this board's exposure from every board's "
                              "statistics, a frame at a time");
    }
    cluster_ = std::move(run);
    return exitOk;
}

pipeline::FrameSink* Daemon::addTileSink(Sinks& sinks)
{
    if (!cluster_ || !cluster_->link)
        return nullptr;
    sinks.push_back(std::make_unique<TileSink>(*cluster_, log_, platform_));
    return sinks.back().get();
}

// A concentrator board: the whole run. Assembles until --frames panoramas, a stop signal, or
// every cluster gone (after all had joined); the exit code says whether some region was black.
int Daemon::runConcentrator(FILE* out)
{
    const auto& desc = platform_.board();
    auto run = std::make_unique<ClusterRun>();
    auto endpoint = openLink(*run, "link.listen: ");
    if (!endpoint)
        return exitUsage;
    if (std::size_t(desc.link->clusters) != run->partition.boards.size()) {
        log_.error("tile_link", "link.clusters is " + std::to_string(desc.link->clusters) + ", the partition in " +
                                    desc.link->partition.string() + " has " +
                                    std::to_string(run->partition.boards.size()) + " boards");
        return exitUsage;
    }
    options_.stream.width = run->partition.width;
    options_.stream.height = run->partition.height;
    if (!startPtp(*run, desc, log_))
        return exitFailed;
    auto conc = cluster::Concentrator::start(run->partition, {},
                                             concentratorConfig(*endpoint, *run, desc));
    if (!conc) {
        log_.error("tile_link", conc.error().describe());
        return exitFailed;
    }
    run->concentrator = std::move(*conc);
    // Exposure control across boards: the clusters with --ae cluster send their statistics;
    // this board's --ae decides over all of them (default fixed:10000).
    if (options_.ae == "cluster") {
        log_.error("ae", "--ae cluster is a cluster board's; a concentrator's --ae (e.g. global) is the decision "
                         "it runs over every board's cameras");
        return exitUsage;
    }
    auto decision = pipeline::makeExposureController(options_.ae);
    if (!decision) {
        log_.error("ae", "--ae: " + decision.error().message());
        return exitUsage;
    }
    run->exposure = std::move(*decision);
    run->concentrator->setExposureDecider(
        [r = run.get()](std::uint64_t frame, const std::vector<std::optional<cluster::StatsReport>>& boards) {
            return decideExposure(*r, frame, boards);
        });
    cluster_ = std::move(run);
    auto& concentrator = *cluster_->concentrator;
    std::fprintf(out, "\nConcentrator: %zu clusters, %dx%d panoramas, listening on %s, links of %s\n",
                 cluster_->partition.boards.size(), options_.stream.width, options_.stream.height,
                 cluster_->endpoint.c_str(), mbps(cluster_->bandwidth).c_str());
    for (std::size_t b = 0; b < cluster_->partition.boards.size(); ++b)
        std::fprintf(out, "  cluster %zu: %zu owned pixels, %zu border partials, %llu bytes a frame\n", b,
                     cluster_->partition.boards[b].layout.owned.size(),
                     cluster_->partition.boards[b].layout.border.size(),
                     static_cast<unsigned long long>(cluster_->partition.tileBytes(b)));
    Sinks sinks;
    if (const int code = openSinks(sinks); code != exitOk)
        return code;
    state_ = "streaming";
    wallStart_ = std::chrono::steady_clock::now();
    virtualStart_ = platform_.clock().now();
    int code = exitOk;
    const auto joinDeadline = wallStart_ + std::chrono::milliseconds(std::int64_t(desc.link->joinTimeoutS * 1000));
    const auto emit = [&](cluster::Assembler::Frame frame) {
        panorama_.width = options_.stream.width;
        panorama_.height = options_.stream.height;
        panorama_.channels = 3;
        panorama_.samples = std::move(frame.rgb);
        noteFrame();
        if (cluster_->ptp && frame_ % kPtpCheckFrames == 0)
            checkPtp(*cluster_, log_);
        for (auto& sink : sinks)
            if (auto s = sink->write(panorama_, frame_); !s) {
                log_.error("output", s.error().message());
                code = exitFailed;
            }
    };
    bool joined = false;
    while ((options_.frames < 0 || frame_ < std::uint64_t(options_.frames)) && !stopSignal() && code == exitOk) {
        concentrator.poll(100);
        for (auto& [name, text] : concentrator.takeEvents())
            log_.info(name, text);
        while ((options_.frames < 0 || frame_ < std::uint64_t(options_.frames)) && code == exitOk)
            if (auto frame = concentrator.nextFrame())
                emit(std::move(*frame));
            else
                break;
        concentrator.sendAcks();
        for (auto& [name, text] : concentrator.takeEvents())
            log_.warn(name, text);
        if (!joined && concentrator.assembler().everyoneJoined()) {
            joined = true;
            cluster_->joinWaitMs = std::uint64_t(
                std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - wallStart_)
                    .count());
        }
        if (!joined && std::chrono::steady_clock::now() > joinDeadline) {
            std::string missing;
            for (std::size_t b = 0; b < cluster_->partition.boards.size(); ++b)
                if (!concentrator.assembler().up(b))
                    missing += (missing.empty() ? "" : ", ") + std::to_string(b);
            log_.error("tile_link", "clusters " + missing + " did not join within " +
                                        std::to_string(desc.link->joinTimeoutS) + " s");
            code = exitFailed;
        }
        if (joined && concentrator.connections() == 0) {
            // Every cluster has left: what is held goes out as it is, then the run ends.
            while ((options_.frames < 0 || frame_ < std::uint64_t(options_.frames)) && code == exitOk)
                if (auto frame = concentrator.assembler().flush())
                    emit(std::move(*frame));
                else
                    break;
            log_.info("tile_link", "every cluster has left after frame " + std::to_string(frame_));
            break;
        }
    }
    state_ = "stopping";
    if (const int signo = stopSignal()) {
        log_.info("signal", std::string("stopping on ") + stopSignalName(signo) + " after frame " +
                                std::to_string(frame_));
        code = exitStopped;
    }
    for (auto& sink : sinks)
        if (auto s = sink->close(); !s) {
            log_.error("output", s.error().message());
            code = exitFailed;
        }
    const auto& st = concentrator.assembler().stats();
    std::fprintf(out,
                 "\nAssembled %llu panoramas (%llu complete, %llu with a cluster's region black), %llu frames "
                 "skipped while clusters joined, %llu late tiles, %llu messages refused, %llu losses, %llu returns; "
                 "assembly latency at most %llu frames (mean %.2f), %.2f s wall\n",
                 static_cast<unsigned long long>(st.assembled), static_cast<unsigned long long>(st.complete),
                 static_cast<unsigned long long>(st.degraded), static_cast<unsigned long long>(st.skipped),
                 static_cast<unsigned long long>(st.lateTiles), static_cast<unsigned long long>(concentrator.rejected()),
                 static_cast<unsigned long long>(st.losses), static_cast<unsigned long long>(st.returns),
                 static_cast<unsigned long long>(st.latencyFramesMax),
                 st.assembled ? double(st.latencyFramesSum) / double(st.assembled) : 0.0, wallSeconds());
    for (std::size_t b = 0; b < cluster_->partition.boards.size(); ++b)
        std::fprintf(out, "  cluster %zu: link needs %s, %llu frames without it%s\n", b,
                     mbps(concentrator.linkNeed()[b]).c_str(), static_cast<unsigned long long>(st.lostFrames[b]),
                     b < cluster_->exposureLast.size() && !cluster_->exposureLast[b].empty()
                         ? (", exposure from frame " + std::to_string(cluster_->exposureFrame) + ": " +
                            exposureText(cluster_->exposureLast[b][0]) +
                            (cluster_->exposureLast[b].size() > 1 ? " (camera 0)" : ""))
                               .c_str()
                         : "");
    if (concentrator.exposureDecisions() > 0)
        std::fprintf(out, "Exposure across boards (--ae %s): %llu decisions (%llu without some board's statistics)\n",
                     options_.ae.c_str(), static_cast<unsigned long long>(concentrator.exposureDecisions()),
                     static_cast<unsigned long long>(concentrator.exposureDecisionsPartial()));
    if (code == exitOk && (st.degraded > 0 || st.losses > 0))
        code = exitDegraded;
    return code;
}

// "tile_link" in the stats: a cluster's link, or the concentrator's assembly.
nlohmann::json Daemon::tileLinkStats() const
{
    if (!cluster_)
        return nullptr;
    Json out = {{"role", board::roleName(platform_.board().role)},
                {"endpoint", cluster_->endpoint},
                {"bandwidth_bytes_per_s", cluster_->bandwidth},
                {"boards", cluster_->partition.boards.size()},
                {"width", cluster_->partition.width},
                {"height", cluster_->partition.height}};
    if (cluster_->ptp)
        out["ptp"] = {{"interface", cluster_->ptp->interface},
                      {"domain", cluster_->ptp->domain},
                      {"clock", board::ptpClockName(cluster_->ptp->clock)},
                      {"max_offset_ns", cluster_->ptp->maxOffsetNs},
                      {"config_dir", cluster_->ptp->configDir.string()},
                      {"offset_ns", cluster_->ptpOffsetNs},
                      {"good", cluster_->ptpGood},
                      {"state", cluster_->ptpState},
                      {"checks", cluster_->ptpChecks},
                      {"beyond_bound", cluster_->ptpBeyond},
                      {"unread", cluster_->ptpUnread}};
    if (cluster_->link) {
        out["board"] = cluster_->board;
        out["tile_bytes_per_frame"] = cluster_->partition.tileBytes(std::size_t(cluster_->board));
        out["need_bytes_per_s"] = cluster_->need;
        out["tiles_sent"] = cluster_->tilesSent;
        out["tiles_unsent"] = cluster_->tilesUnsent;
        out["link_downs"] = cluster_->linkDowns;
        out["bytes_sent"] = cluster_->link->bytesSent();
        out["last_link_frame"] = cluster_->link->lastFrame();
        if (const auto* remote = remoteExposure())
            out["exposure"] = {{"mode", "cluster"}, {"answers", remote->answers()}, {"kept", remote->kept()}};
    }
    if (cluster_->concentrator) {
        const auto& c = *cluster_->concentrator;
        const auto& st = c.assembler().stats();
        Json links = Json::array();
        const auto received = c.framesReceived();
        for (std::size_t b = 0; b < cluster_->partition.boards.size(); ++b)
            links.push_back({{"board", b},
                             {"tile_bytes_per_frame", cluster_->partition.tileBytes(b)},
                             {"need_bytes_per_s", c.linkNeed()[b]},
                             {"frames_received", received[b]},
                             {"frames_without_it", st.lostFrames[b]}});
        out["assembled"] = st.assembled;
        out["complete"] = st.complete;
        out["degraded"] = st.degraded;
        out["skipped_while_joining"] = st.skipped;
        out["late_tiles"] = st.lateTiles;
        out["rejected_messages"] = c.rejected();
        out["refused_connections"] = c.refusedConnections();
        out["silent_peers_dropped"] = c.silentDropped();
        out["ptp_hellos_beyond_bound"] = c.ptpBeyond();
        out["losses"] = st.losses;
        out["returns"] = st.returns;
        out["ended"] = st.ended;
        out["latency_frames_max"] = st.latencyFramesMax;
        out["latency_frames_mean"] = st.assembled ? double(st.latencyFramesSum) / double(st.assembled) : 0.0;
        out["max_pending_frames"] = st.maxPendingFrames;
        out["max_timestamp_spread_ns"] = st.maxTimestampSpreadNs;
        out["join_wait_ms"] = cluster_->joinWaitMs;
        out["output_bytes_per_frame"] = std::uint64_t(cluster_->partition.width) * std::uint64_t(cluster_->partition.height) * 3;
        out["links"] = links;
        Json boards = Json::array();
        for (const auto& b : cluster_->exposureLast) {
            Json cams = Json::array();
            for (const auto& e : b)
                cams.push_back({{"exposure_us", e.exposureUs}, {"gain", e.gain}});
            boards.push_back(cams);
        }
        out["exposure"] = {{"mode", options_.ae},
                           {"decisions", c.exposureDecisions()},
                           {"decisions_without_some_board", c.exposureDecisionsPartial()},
                           {"last_frame", c.lastExposureFrame()},
                           {"applies_from", cluster_->exposureFrame},
                           {"boards", boards}};
    }
    return out;
}

} // namespace camhead::app
