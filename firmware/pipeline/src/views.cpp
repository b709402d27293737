// Views (--view NAME:YAW,PITCH,HFOV,WxH): parsing, and the streamer's view jobs (their LUTs,
// framebuffers and frames; ip/stitcher-jobs.md).
#include "camhead/pipeline/streamer.hpp"

#include "camhead/regs/panohead_manifest.hpp"

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <numbers>
#include <thread>

namespace camhead::pipeline {

namespace {

constexpr double kDeg = std::numbers::pi / 180;

// A whole decimal number within [min, max] (no blanks, no hexadecimal).
bool number(std::string_view text, double min, double max, double& out)
{
    if (text.empty() || text.size() > 32 || std::isspace(static_cast<unsigned char>(text.front())) ||
        text.find_first_of("xX") != std::string_view::npos)
        return false;
    const std::string s(text);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || !std::isfinite(v) || v < min || v > max)
        return false;
    out = v;
    return true;
}

} // namespace

lut::GridParams ViewConfig::grid() const
{
    lut::GridParams g;
    g.type = lut::GridType::rectilinear;
    g.width = width;
    g.height = height;
    g.yaw = yaw;
    g.pitch = pitch;
    g.hfov = hfov;
    return g;
}

Status parseViewPose(std::string_view text, ViewConfig& view)
{
    double v[3] = {};
    const double lo[3] = {-180, -90, 1}, hi[3] = {180, 90, 150};
    const char* what[3] = {"yaw (degrees, -180..180)", "pitch (degrees, -90..90)", "hfov (degrees, 1..150)"};
    std::size_t at = 0;
    for (int i = 0; i < 3; ++i) {
        const std::size_t comma = i < 2 ? text.find(',', at) : text.size();
        if (comma == std::string_view::npos)
            return fail(Errc::invalid_argument, "'" + std::string(text) + "': expected YAW,PITCH,HFOV in degrees");
        if (!number(text.substr(at, comma - at), lo[i], hi[i], v[i]))
            return fail(Errc::invalid_argument, "'" + std::string(text) + "': bad " + what[i]);
        at = comma + 1;
    }
    view.yaw = v[0] * kDeg;
    view.pitch = v[1] * kDeg;
    view.hfov = v[2] * kDeg;
    return ok();
}

Result<ViewConfig> parseView(std::string_view text)
{
    const auto bad = [&](const std::string& what) {
        return fail(Errc::invalid_argument, "'" + std::string(text) + "': " + what +
                                                " (expected NAME:YAW,PITCH,HFOV,WxH, degrees)");
    };
    const std::size_t colon = text.find(':');
    if (colon == std::string_view::npos)
        return bad("no NAME:");
    ViewConfig view;
    view.name = std::string(text.substr(0, colon));
    if (view.name.empty() || view.name.size() > 32)
        return bad("a name of 1..32 characters");
    for (const char c : view.name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
            return bad("the name may hold only letters, digits, '_' and '-'");
    const std::string_view rest = text.substr(colon + 1);
    const std::size_t last = rest.rfind(',');
    if (last == std::string_view::npos)
        return bad("no size");
    if (auto s = parseViewPose(rest.substr(0, last), view); !s)
        return bad(s.error().message().substr(s.error().message().find(':') + 2));
    const std::string size(rest.substr(last + 1));
    int w = 0, h = 0;
    char x = 0, extra = 0;
    const int maxW = int(regs::panohead::capability::max_out_width), maxH = int(regs::panohead::capability::max_out_height);
    if (std::sscanf(size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 || h < 8 || w > maxW ||
        h > maxH)
        return bad("a size WxH within 16x8.." + std::to_string(maxW) + "x" + std::to_string(maxH) +
                   " (the stitcher's max_out_width x max_out_height)");
    view.width = w;
    view.height = h;
    return view;
}

std::string viewSpec(const ViewConfig& view)
{
    char text[160];
    std::snprintf(text, sizeof text, "%s:%g,%g,%g,%dx%d", view.name.c_str(), view.yaw / kDeg, view.pitch / kDeg,
                  view.hfov / kDeg, view.width, view.height);
    return text;
}

namespace {

// The cache key of a view's grid: its pose to 1e-6 degree and its size.
std::string viewKey(const ViewConfig& view)
{
    char key[128];
    std::snprintf(key, sizeof key, "rect-y%.6f,p%.6f,h%.6f-%dx%d", view.yaw / kDeg, view.pitch / kDeg,
                  view.hfov / kDeg, view.width, view.height);
    return key;
}

} // namespace

Status Streamer::buildViews()
{
    stitcher_->clearViews();
    views_.clear();
    const calib::Rig working = workingRig();
    for (const ViewConfig& config : config_.views) {
        View view{config, LutManager([this](const std::string& name, const std::string& message) { event(name, message); }), {}, nullptr};
        if (auto s = view.luts.buildGrid(working, config.grid(), viewKey(config), config_, maxK()); !s)
            return fail(Error(s.error()).context("view " + config.name));
        const std::uint32_t stride = drivers::StitcherDriver::framebufferStride(config.width);
        for (std::size_t i = 0; i < 2; ++i) {
            auto fb = platform_.dma().allocate(std::size_t(stride) * std::size_t(config.height),
                                               "view " + config.name + " framebuffer" + std::to_string(i));
            if (!fb)
                return fail(fb.error());
            view.framebuffers[i] = fb->get();
            buffers_.push_back(std::move(*fb));
        }
        drivers::StitcherViewOutput output;
        output.framebuffers = view.framebuffers;
        output.stride = stride;
        auto added = stitcher_->addView(view.luts.file(), unsigned(maxK()), output);
        if (!added)
            return fail(Error(added.error()).context("view " + config.name));
        views_.push_back(std::move(view));
    }
    return ok();
}

// A move's LUT, built on its own thread from copies of everything it reads; its warnings are
// kept and replayed as events on the frame loop's thread when it is swapped in.
struct Streamer::PendingView {
    ViewConfig target;
    std::vector<std::pair<std::string, std::string>> events;
    LutManager luts{[this](const std::string& name, const std::string& message) { events.emplace_back(name, message); }};
    Status built = ok();
    std::atomic<bool> done{false};
    bool restart = false; // the frame loop's: a rebuild came while it built
    std::thread thread;
    ~PendingView()
    {
        if (thread.joinable())
            thread.join();
    }
};

Status Streamer::rebuildAllLuts(bool& committed)
{
    committed = false;
    const calib::Rig working = workingRig();
    const auto toEvents = [this](const std::string& name, const std::string& message) { event(name, message); };
    LutManager panorama{toEvents};
    if (auto s = panorama.build(working, config_, maxK()); !s)
        return s;
    std::vector<LutManager> views;
    for (const View& view : views_) {
        views.emplace_back(toEvents);
        if (auto s = views.back().buildGrid(working, view.config.grid(), viewKey(view.config), config_, maxK()); !s)
            return fail(Error(s.error()).context("view " + view.config.name));
    }
    // Every LUT is built: now they replace the old ones. An upload that fails from here on is
    // the stitcher's or the DMA's error and leaves the LUTs part new, part old: `committed`
    // tells the caller not to put its settings back.
    committed = true;
    luts_ = std::move(panorama);
    if (auto s = uploadLut(); !s)
        return s;
    for (std::size_t v = 0; v < views_.size(); ++v) {
        View& view = views_[v];
        view.luts = std::move(views[v]);
        if (auto s = stitcher_->replaceViewLut(v, view.luts.file(), unsigned(maxK())); !s)
            return fail(Error(s.error()).context("view " + view.config.name));
        // A move still building read the old rig and settings: start it again from these (its
        // LUT would otherwise come in later with the old blend or camera set).
        // One still running is restarted when it ends (swapPendingViews), so a rebuild never
        // adds a build beside it.
        if (view.pending && !view.pending->done.load()) {
            view.pending->restart = true;
        } else if (view.pending) {
            const ViewConfig target = view.pending->target;
            if (auto s = startMove(view, target); !s)
                return s;
        }
    }
    return ok();
}

Status Streamer::reloadViewLuts()
{
    for (std::size_t v = 0; v < views_.size(); ++v)
        if (auto s = stitcher_->replaceViewLut(v, views_[v].luts.file(), unsigned(maxK())); !s)
            return fail(Error(s.error()).context("view " + views_[v].config.name));
    return ok();
}

Status Streamer::moveView(const std::string& name, const ViewConfig& moved)
{
    auto found = std::find_if(views_.begin(), views_.end(), [&](const View& v) { return v.config.name == name; });
    if (found == views_.end())
        return fail(Errc::not_found, "no view '" + name + "'");
    std::erase_if(superseded_, [](const auto& p) { return p->done.load(); }); // joined as they go
    if (found->pending && !found->pending->done.load() && superseded_.size() >= kMaxSupersededMoves)
        return fail(Errc::busy, "view " + name + ": " + std::to_string(superseded_.size()) +
                                    " superseded moves are still building; try again when they are done");
    ViewConfig target = found->config;
    target.yaw = moved.yaw;
    target.pitch = moved.pitch;
    target.hfov = moved.hfov;
    return startMove(*found, target);
}

// A build of `target` for `view` on its own thread; a build still running for the view is
// superseded: kept until its thread ends (it reads its PendingView), never waited for here.
Status Streamer::startMove(View& view, const ViewConfig& target)
{
    auto pending = std::make_shared<PendingView>();
    pending->target = target;
    // Everything the build reads, copied: the frame loop goes on meanwhile.
    pending->thread = std::thread([p = pending.get(), working = workingRig(), config = config_, k = maxK()] {
        // Nothing may leave the thread (an escaping exception is std::terminate, the daemon
        // gone without standby): a failed allocation is a failed move.
        try {
            p->built = p->luts.buildGrid(working, p->target.grid(), viewKey(p->target), config, k);
        } catch (const std::exception& e) {
            p->built = fail(Errc::no_memory, std::string("building the view's LUT: ") + e.what());
        }
        p->done.store(true);
    });
    if (view.pending && !view.pending->done.load())
        superseded_.push_back(std::move(view.pending));
    view.pending = std::move(pending); // a finished one is joined as it is dropped
    return ok();
}

Status Streamer::swapPendingViews()
{
    std::erase_if(superseded_, [](const auto& p) { return p->done.load(); });
    for (std::size_t v = 0; v < views_.size(); ++v) {
        View& view = views_[v];
        if (!view.pending)
            continue;
        PendingView& p = *view.pending;
        // A build in progress is left for a later frame.
        if (!p.done.load())
            continue;
        if (p.thread.joinable())
            p.thread.join();
        if (p.restart) { // built from the rig and settings before a rebuild: again from these
            const ViewConfig target = p.target;
            if (auto s = startMove(view, target); !s)
                return s;
            continue;
        }
        for (auto& [name, message] : p.events)
            event(name, message);
        Status s = p.built;
        if (s)
            s = stitcher_->replaceViewLut(v, p.luts.file(), unsigned(maxK()));
        if (!s) {
            event("view_errors", "view " + view.config.name + ": moving it to " + viewSpec(p.target) +
                                     " failed (it stays at " + viewSpec(view.config) + "): " + s.error().message());
        } else {
            view.luts = std::move(p.luts);
            view.luts.setEvent([this](const std::string& name, const std::string& message) { event(name, message); });
            view.config = p.target;
            auto stored = std::find_if(config_.views.begin(), config_.views.end(),
                                       [&](const ViewConfig& c) { return c.name == view.config.name; });
            if (stored != config_.views.end())
                *stored = view.config;
        }
        view.pending.reset();
    }
    return ok();
}

Status Streamer::viewFrame(std::size_t index, image::Image8& out) const
{
    if (!stitcher_ || index >= views_.size() || index >= stitcher_->viewCount())
        return fail(Errc::not_found, "no view " + std::to_string(index));
    const auto* fb = views_[index].framebuffers[stitcher_->viewLastFramebuffer(index)];
    if (auto s = const_cast<hal::DmaBuffer*>(fb)->syncForCpu(0, fb->size()); !s)
        return s;
    out.width = stitcher_->viewWidth(index);
    out.height = stitcher_->viewHeight(index);
    out.channels = 3;
    out.samples.resize(std::size_t(out.width) * std::size_t(out.height) * 3);
    for (int y = 0; y < out.height; ++y)
        std::memcpy(out.samples.data() + std::size_t(y) * std::size_t(out.width) * 3,
                    fb->cpu() + std::size_t(y) * stitcher_->viewStride(index), std::size_t(out.width) * 3);
    return ok();
}

const std::vector<drivers::StitcherJobPerf>& Streamer::lastJobs() const
{
    static const std::vector<drivers::StitcherJobPerf> none;
    return stitcher_ ? stitcher_->lastJobs() : none;
}

} // namespace camhead::pipeline
