// camheadd's stats: what --stats-json writes, the control socket's "stats" returns and
// /events sends per frame.
#include "daemon.hpp"
#include "tonemap_names.hpp"

#include "camhead/flow/flow_viz.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/pipeline/exposure_modes.hpp"

namespace camhead::app {

namespace {

using Json = nlohmann::json;

Json stepsJson(const std::vector<pipeline::StepTiming>& steps)
{
    Json out = Json::array();
    for (const auto& s : steps)
        out.push_back({{"step", s.step}, {"ms", millis(s.duration)}, {"wall_ms", millis(s.wall)}});
    return out;
}

// --stats-json F: next to it F's stem + "-exposure.png", the exposure and gain chart.
std::filesystem::path exposureChartPath(const std::string& statsJson)
{
    std::filesystem::path p = statsJson;
    return p.parent_path() / (p.stem().string() + "-exposure.png");
}

} // namespace

Json Daemon::cameras()
{
    Json out = Json::array();
    if (streamer_) {
        for (const auto& c : streamer_->cameraStatus())
            out.push_back({{"slot", c.slot},
                           {"state", pipeline::cameraStateName(c.state)},
                           {"exposure_us", c.exposureUs},
                           {"gain", c.gain},
                           {"frames", c.frames},
                           {"errors", c.errors},
                           {"last_error", c.lastError}});
        return out;
    }
    for (const auto& s : bringup_.sensors)
        out.push_back({{"slot", s.slot},
                       {"state", s.error ? "absent" : "up"},
                       {"exposure_us", 0},
                       {"gain", 0},
                       {"frames", 0},
                       {"errors", s.error ? 1 : 0},
                       {"last_error", s.error ? s.error->describe() : ""}});
    return out;
}

Json Daemon::statsJson()
{
    const double wall = wallSeconds(), virt = streamer_ ? virtualSeconds() : 0.0;
    Json failed = Json::array();
    Json cams = cameras();
    for (const auto& c : cams)
        if (c["state"] != "up")
            failed.push_back(c["slot"]);
    Json health = Json::object();
    if (streamer_)
        for (const auto& [event, n] : streamer_->health())
            health[event] = n;
    if (server_) {
        health["control_requests"] = server_->requests();
        health["control_clients_dropped"] = server_->droppedSlow();
        health["control_clients_refused"] = server_->refusedFull();
        health["control_clients_idle_closed"] = server_->closedIdle();
        health["control_writes_refused"] = server_->refusedWrite();
    }
    if (web_) {
        const auto c = web_->counters();
        health["http_requests"] = c.requests;
        health["http_writes_refused"] = c.writesRefused;
        health["http_streams_refused"] = c.streamsRefused;
        health["http_frames_encoded"] = c.framesEncoded;
        health["http_frames_sent"] = c.framesSent;
    }
    Json steps = stepsJson(bringup_.steps);
    if (streamer_)
        for (auto& s : stepsJson(streamer_->steps()))
            steps.push_back(s);
    return Json{{"board", platform_.board().name},
                {"clock", platform_.emulated() ? "virtual" : "wall"},
                {"frames", frame_},
                {"wall_s", wall},
                {"virtual_s", virt},
                {"fps", {{"wall", wall > 0 ? double(frame_) / wall : 0.0}, {"virtual", virtualFps()}}},
                {"bringup", {{"ms", millis(bringup_.elapsed)}, {"sensors_up", bringup_.sensorsUp()},
                             {"sensors", bringup_.sensors.size()}}},
                {"steps", steps},
                {"ae", aeSpec_},
                {"blend", streamer_ ? pipeline::blendName(streamer_->config()) : ""},
                {"cameras", cams},
                {"failed_cameras", failed},
                {"coverage", streamer_ ? streamer_->coverage() : 0.0},
                {"health", health}};
}

// --stats-json and "stats" additions of issue 6 (clipped fractions, dynamic
// range, per-camera exposure class) and issue 11 (flow magnitudes).
void Daemon::addHdrAndFlow(Json& out)
{
    if (!streamer_)
        return;
    out["hdr"] = options_.stream.hdr ? "pairs" : "off";
    out["tonemap"] = tonemapName(streamer_->config().tonemap);
    if (frame_ > 0) {
        if (auto fs = streamer_->frameStats()) {
            Json hdr;
            if (auto* pe = dynamic_cast<const exposure::PipelineExposure*>(streamer_->exposureController()))
                hdr = exposure::hdrStatsJson(*pe, *fs);
            else
                hdr = Json{{"clipped_high_fraction", fs->clippedHighFraction()},
                           {"clipped_low_fraction", fs->clippedLowFraction()},
                           {"dynamic_range_stops", fs->dynamicRangeStops()}};
            // Per camera: the class the controller planned, next to the
            // exposure and gain the frame was taken with (already in "cameras").
            if (hdr.contains("exposure")) {
                const Json& planned = hdr["exposure"];
                for (std::size_t c = 0; c < out["cameras"].size() && c < planned.size(); ++c)
                    out["cameras"][c]["exposure_class"] = planned[c]["exposure_class"];
                hdr.erase("exposure");
            }
            for (auto& [key, value] : hdr.items())
                out[key] = value;
        } else {
            log_.warn("stats", "stitcher statistics: " + fs.error().message());
        }
    }
    if (flow_ && flow_->frames() > 1) {
        const auto field = flow_->flow();
        constexpr int cols = 4, rows = 2;
        const auto regions = flow::meanMagnitudePerRegion(field, cols, rows);
        const auto overall = flow::meanMagnitudePerRegion(field, 1, 1);
        out["flow"] = {{"unit", "px/frame"},
                       {"frames", flow_->frames()},
                       {"mean_magnitude", overall.empty() ? 0.0f : overall.front()},
                       {"grid", {cols, rows}},
                       {"region_mean_magnitude", regions}};
        // latitudes within +-30 deg of an equirect panorama, 1/16 of the width off each edge
        const int w = field.u.width, h = field.u.height;
        const auto band = flow::meanFlow(field, w / 16, h / 3, w - w / 16, h - h / 3);
        out["flow"]["equator"] = {{"window", {w / 16, h / 3, w - w / 16, h - h / 3}},
                                  {"mean_u", band.u}, {"mean_v", band.v}, {"mean_magnitude", band.magnitude}};
    }
}

Json Daemon::seriesJson() const
{
    Json cams = Json::array();
    for (std::size_t i = 0; i < series_.size(); ++i) {
        Json exposure = Json::array(), gain = Json::array();
        for (const auto& [e, g] : series_[i]) {
            exposure.push_back(e);
            gain.push_back(g);
        }
        cams.push_back({{"slot", i}, {"exposure_us", exposure}, {"gain", gain}});
    }
    return {{"frames", seriesFrames_}, {"cameras", cams}};
}

// One /events message: the frame, rates, health and per camera what the page charts
// (exposure, gain, class, the receiver's mean, clipping and 64-bin histogram).
Json Daemon::frameEvent()
{
    Json out = statsJson();
    addHdrAndFlow(out);
    Json e{{"frame", frame_}, {"wall_s", out["wall_s"]}, {"virtual_s", out["virtual_s"]},
           {"fps_wall", out["fps"]["wall"]}, {"fps_virtual", out["fps"]["virtual"]},
           {"coverage", out["coverage"]}, {"health", out["health"]}, {"cameras", out["cameras"]}};
    if (streamer_) {
        const auto& frameStats = streamer_->cameraStats();
        for (std::size_t i = 0; i < e["cameras"].size() && i < frameStats.size(); ++i) {
            const auto& fs = frameStats[i];
            if (!fs.statsValid)
                continue;
            std::uint64_t pixels = 0;
            for (const auto n : fs.histogram)
                pixels += n;
            auto& cam = e["cameras"][i];
            cam["mean"] = fs.mean;
            cam["histogram"] = fs.histogram;
            cam["clip_high_fraction"] = pixels ? double(fs.clipHigh) / double(pixels) : 0.0;
            cam["clip_low_fraction"] = pixels ? double(fs.clipLow) / double(pixels) : 0.0;
        }
    }
    return e;
}

Status Daemon::writeStats(int exitCode)
{
    if (options_.statsJson.empty())
        return ok();
    Json stats = statsJson();
    stats["exit_code"] = exitCode;
    stats["error"] = log_.firstError().empty() ? Json() : Json(log_.firstError());
    addHdrAndFlow(stats);
    if (cluster_)
        stats["tile_link"] = tileLinkStats();
    if (!seriesFrames_.empty())
        stats["series"] = seriesJson();
    // The document first: a chart that cannot be written (its derived name too long, say)
    // must not cost the run its statistics.
    const std::string text = stats.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
    if (auto s = writeFileAtomic(options_.statsJson, text); !s)
        return fail(Errc::io, "--stats-json " + s.error().message());
    if (!seriesFrames_.empty())
        if (auto s = writeExposureChart(exposureChartPath(options_.statsJson)); !s)
            return fail(Errc::io, "--stats-json chart " + s.error().message());
    return ok();
}

} // namespace camhead::app
