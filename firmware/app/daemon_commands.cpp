// camheadd's answers to the control commands (control/commands.hpp's table): the socket and
// HTTP reach these between frames.
#include "daemon.hpp"

#include "camhead/control/register_request.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/exposure/schedule.hpp"
#include "camhead/pipeline/exposure.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace camhead::app {

Result<nlohmann::json> Daemon::status(const Json&)
{
    Json out{{"state", state_}, {"board", platform_.board().name}, {"frame", frame_}, {"cameras", cameras()}};
    if (streamer_ && !streamer_->config().views.empty()) {
        Json views = Json::array();
        for (const auto& view : streamer_->config().views)
            views.push_back(pipeline::viewSpec(view));
        out["views"] = views;
        // The stitcher's LUT jobs of the last frame (the panorama first): its time a frame is their sum.
        Json jobs = Json::array();
        for (const auto& job : streamer_->lastJobs())
            jobs.push_back({{"width", job.width}, {"height", job.height}, {"cycles", job.perf.cycles},
                            {"ddr_read_bytes", job.perf.ddrReadBytes}, {"ddr_write_bytes", job.perf.ddrWriteBytes}});
        out["stitcher_jobs"] = jobs;
    }
    return out;
}

Result<nlohmann::json> Daemon::stats(const Json&)
{
    Json out = statsJson();
    addHdrAndFlow(out);
    return Json{{"stats", out}};
}

Result<nlohmann::json> Daemon::regs(const Json&)
{
    Json list = Json::array();
    for (const auto& i : platform_.design().instances)
        list.push_back({{"instance", i.name}, {"core", i.ip->name}, {"base", i.base}, {"size", i.size}});
    return Json{{"instances", list}};
}

Result<nlohmann::json> Daemon::regRead(const Json& request) { return readRegister(request, false); }

Result<nlohmann::json> Daemon::regWrite(const Json& request) { return readRegister(request, true); }

// reg.read, and reg.write (the write, then the read back): the arguments are checked
// against the register map before the window is touched.
Result<nlohmann::json> Daemon::readRegister(const Json& request, bool write)
{
    auto target = control::registerTarget(platform_.design(), request);
    if (!target)
        return fail(target.error());
    if (!write)
        if (auto readable = control::registerRead(*target); !readable)
            return fail(readable.error());
    auto window = platform_.window(std::string(target->instance->name));
    if (!window)
        return fail(window.error());
    if (write) {
        auto checked = control::registerWrite(*target, request);
        if (!checked)
            return fail(checked.error());
        if (auto s = (*window)->write32(target->offset, checked->value); !s)
            return fail(s.error());
        log_.info("reg.write", "control: wrote " + hex(checked->value, 8) + " to " +
                                   std::string(target->instance->name) + "." + std::string(checked->reg->name) +
                                   " (offset " + hex(target->offset) + ")");
    }
    auto value = (*window)->read32(target->offset);
    if (!value)
        return fail(value.error());
    return Json{{"value", *value}};
}

Result<nlohmann::json> Daemon::set(const Json& request)
{
    if (!streamer_)
        return fail(Errc::refused, "not streaming");
    // Every key is checked before anything is applied: a refused set changes nothing.
    for (const auto& [key, value] : request.items())
        if (key != "cmd" && key != "id" && key != "ae" && key != "blend" && key != "hdr_ratio" && key != "view")
            return fail(Errc::invalid_argument,
                        "set takes \"ae\", \"blend\", \"hdr_ratio\" and \"view\", not \"" + key + "\"");
    const bool hdr = hdrConfig_.hdr == exposure::HdrMode::pairs;
    std::unique_ptr<pipeline::ExposureController> controller;
    std::optional<lut::BlendMode> mode;
    std::optional<exposure::ControllerConfig> pairs; // HDR: the new pairs controller's config
    if (request.contains("ae")) {
        if (!request["ae"].is_string())
            return fail(Errc::invalid_argument, "\"ae\" must be a string");
        const std::string ae = request["ae"].get<std::string>();
        if (hdr) { // the mode drives the pairs controller, which stays
            pairs = hdrConfig_;
            if (auto s = exposure::parseAeMode(ae, *pairs); !s)
                return fail(Errc::invalid_argument,
                            "with --hdr pairs \"ae\" takes on, global or fixed:US, got '" + ae.substr(0, 60) + "'");
        } else {
            auto made = pipeline::makeExposureController(ae);
            if (!made)
                return fail(made.error());
            controller = std::move(*made);
        }
    }
    if (request.contains("hdr_ratio")) {
        if (!hdr)
            return fail(Errc::refused, "\"hdr_ratio\" needs camheadd --hdr pairs");
        const Json& r = request["hdr_ratio"];
        const std::string text = r.is_string() ? r.get<std::string>() : r.is_number() ? r.dump() : std::string();
        if (!pairs)
            pairs = hdrConfig_;
        if (text.empty() || !exposure::parseHdrRatio(text, *pairs))
            return fail(Errc::invalid_argument, "\"hdr_ratio\" takes a ratio 1..256, \"adaptive\" or \"coverage\"");
    }
    if (request.contains("blend")) {
        if (!request["blend"].is_string())
            return fail(Errc::invalid_argument, "\"blend\" must be a string");
        mode = lut::blendModeFromName(request["blend"].get<std::string>());
        if (!mode)
            return fail(Errc::invalid_argument, "\"blend\" takes nearest, feather or gaussian");
    }
    // "view": "NAME YAW,PITCH,HFOV" (degrees) moves a --view; its size stays.
    std::optional<std::pair<std::string, pipeline::ViewConfig>> moved;
    if (request.contains("view")) {
        if (!request["view"].is_string())
            return fail(Errc::invalid_argument, "\"view\" must be a string \"NAME YAW,PITCH,HFOV\"");
        const std::string text = request["view"].get<std::string>();
        const auto space = text.find(' ');
        if (space == std::string::npos)
            return fail(Errc::invalid_argument, "\"view\" takes \"NAME YAW,PITCH,HFOV\" (degrees), got '" +
                                                    text.substr(0, 80) + "'");
        const std::string name = text.substr(0, space);
        const auto& views = streamer_->config().views;
        const auto found = std::find_if(views.begin(), views.end(), [&](const auto& v) { return v.name == name; });
        if (found == views.end())
            return fail(Errc::not_found, "\"view\": no view '" + name.substr(0, 40) + "' (camheadd --view names them)");
        pipeline::ViewConfig pose = *found;
        if (auto s = pipeline::parseViewPose(text.substr(space + 1), pose); !s)
            return fail(Errc::invalid_argument, "\"view\" " + s.error().message());
        moved.emplace(name, pose);
    }
    if (!controller && !mode && !pairs && !moved)
        return fail(Errc::invalid_argument, "set needs \"ae\", \"blend\", \"hdr_ratio\" or \"view\"");
    if (moved) { // its LUT is built in the background and swapped in at a frame's start
        if (auto s = streamer_->moveView(moved->first, moved->second); !s)
            return fail(s.error());
        log_.info("set", "control: view " + request["view"].get<std::string>() + " (LUT building)");
    }
    if (pairs) {
        const std::string before = hdrAe_;
        if (request.contains("ae"))
            hdrAe_ = request["ae"].get<std::string>();
        if (auto s = startHdrPairs(*pairs); !s) {
            hdrAe_ = before;
            return fail(s.error());
        }
        log_.info("set", "control: exposure " + aeSpec_);
    }
    if (mode) { // with the pairs controller, the steps that can still fail go first
        if (auto s = streamer_->setBlend(*mode); !s)
            return fail(s.error());
        log_.info("set", "control: blend " + request["blend"].get<std::string>());
    }
    if (controller) {
        streamer_->setExposureController(std::move(controller));
        aeSpec_ = request["ae"].get<std::string>();
        log_.info("set", "control: exposure " + aeSpec_);
    }
    Json reply{{"ae", aeSpec_}, {"blend", pipeline::blendName(streamer_->config())}};
    if (moved) // being built: status's "views" says it once it is in
        reply["view"] = pipeline::viewSpec(moved->second);
    if (hdr)
        reply["hdr_ratio"] = hdrConfig_.coverage || hdrConfig_.hdrRatio == 0 ? Json(exposure::hdrRatioName(hdrConfig_))
                                                                             : Json(hdrConfig_.hdrRatio);
    return reply;
}

Result<nlohmann::json> Daemon::snapshot(const Json& request)
{
    std::string path;
    if (request.contains("path")) {
        if (!request["path"].is_string())
            return fail(Errc::invalid_argument, "\"path\" must be a string");
        path = request["path"].get<std::string>();
    }
    auto written = writeSnapshot(path);
    if (!written)
        return fail(written.error());
    return Json{{"path", *written}};
}

// "snapshot": a PNG of the last panorama in --snapshot-dir, under a plain file name
// (no '/', not starting with '.') or a generated unique one; never over an existing
// file or through a symlink (writeFileAtomic exclusive).
Result<std::string> Daemon::writeSnapshot(const std::string& requested)
{
    if (options_.snapshotDir.empty())
        return fail(Errc::refused, "snapshot needs --snapshot-dir DIR (the directory snapshots are written to)");
    if (requested.size() > 255 || (!requested.empty() && (requested.find('/') != std::string::npos ||
                                                          requested.find('\0') != std::string::npos ||
                                                          requested.front() == '.')))
        return fail(Errc::invalid_argument, "\"path\" must be a file name in --snapshot-dir (no '/', not "
                                            "starting with '.', at most 255 bytes)");
    if (panorama_.samples.empty())
        return fail(Errc::refused, "no frame streamed yet");
    const std::filesystem::path dir = options_.snapshotDir;
    // The PNG is encoded in a private directory, then linked into place exclusively.
    std::string scratch = (dir / ".snapshot-XXXXXX").string();
    if (!::mkdtemp(scratch.data()))
        return fail(Errc::io, "snapshot: cannot make a temporary directory in " + dir.string() + ": " +
                                  std::strerror(errno));
    const auto encoded = std::filesystem::path(scratch) / "snapshot.png";
    auto written = image::writePng(encoded, panorama_);
    Result<std::vector<std::uint8_t>> bytes = written ? readFileLimited(encoded.string(), std::size_t(1) << 30)
                                                      : Result<std::vector<std::uint8_t>>(fail(written.error()));
    std::error_code ec;
    std::filesystem::remove_all(scratch, ec);
    if (!bytes)
        return fail(bytes.error());
    std::filesystem::path path;
    for (int attempt = 0; attempt < 1000; ++attempt) {
        std::string name = requested;
        if (name.empty()) {
            char generated[64];
            std::snprintf(generated, sizeof generated, attempt ? "snapshot-%06llu-%d.png" : "snapshot-%06llu.png",
                          static_cast<unsigned long long>(frame_), attempt + 1);
            name = generated;
        }
        path = dir / name;
        auto s = writeFileAtomic(path.string(), *bytes, /*exclusive=*/true);
        if (s)
            break;
        if (s.error().code() != Errc::busy || !requested.empty())
            return fail(s.error());
    }
    log_.info("snapshot", "snapshot " + path.string());
    return path.string();
}

} // namespace camhead::app
