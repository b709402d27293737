// Streaming pipeline: camera ports, LUT build and upload, frame-sync loop, health and exposure control.
#include "camhead/pipeline/streamer.hpp"


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <utility>

namespace camhead::pipeline {

using namespace std::chrono_literals;

namespace {

// What the receivers deliver to the stitcher: 10-bit codes (RAW10 sensors) above a black
// level of 64 codes (SOURCE_LEVELS; the inverse response table is built for the same).
constexpr unsigned kSourceBits = 10;
constexpr unsigned kSourceBlack = 64;
// Frame periods a frame() waits for a camera whose receiver has none yet (its health check
// drops it after fewer: camera_port.cpp kMaxStalls).
constexpr int kFirstFramePeriods = 8;

} // namespace

Streamer::Streamer(platform::Platform& platform, BringupReport& bringup, calib::Rig rig)
    : platform_(platform), bringup_(bringup), rig_(std::move(rig)),
      luts_([this](const std::string& name, const std::string& message) { event(name, message); })
{
}

Streamer::~Streamer() { (void)stop(); }

Status Streamer::time(const std::string& step, const std::function<Status()>& body)
{
    const auto start = platform_.clock().now();
    const auto wallStart = std::chrono::steady_clock::now();
    auto status = body();
    steps_.push_back({step, platform_.clock().now() - start,
                      std::chrono::duration_cast<hal::Nanos>(std::chrono::steady_clock::now() - wallStart)});
    if (!status)
        return fail(Error(status.error()).context(step));
    return ok();
}

Status Streamer::startSensors(const StreamConfig& config)
{
    const auto& board = platform_.board();
    muxes_ = std::make_unique<MuxSet>(platform_);
    const PortEvents events{[this](const std::string& name, const std::string& message) { event(name, message); },
                            [this](const std::string& name, std::uint64_t n) { count(name, n); }};
    for (const auto& slot : board.sensors) {
        const auto& probe = bringup_.sensors.at(std::size_t(&slot - board.sensors.data()));
        auto port = makeCameraPort(platform_, slot, !probe.error, probe.source, *muxes_, events);
        if (!port)
            return fail(Error(port.error()).context("camera " + std::to_string(slot.slot)));
        auto& camera = **port;
        camera.up = !probe.error;
        camera.state = camera.up ? CameraState::up : CameraState::absent;
        if (probe.error) {
            camera.lastError = probe.error->describe();
            count("sensors_absent"); // logged by bring-up's caller
        }
        cameras_.push_back(std::move(*port));
    }
    exposures_.assign(cameras_.size(), 0);
    gains_.assign(cameras_.size(), 0);
    // The controller's answer for frame 0 (no statistics yet) is the first exposure.
    std::vector<ExposureRequest> initial(cameras_.size(), ExposureRequest{config.exposureUs, config.gain});
    if (controller_) {
        controller_->setControlDelay(controlDelay());
        stats_.assign(cameras_.size(), CameraFrameStats{});
        for (std::size_t c = 0; c < cameras_.size(); ++c) {
            stats_[c].slot = cameras_[c]->slot().slot;
            stats_[c].up = cameras_[c]->up;
        }
        initial = controller_->update(0, stats_);
        if (initial.size() != cameras_.size())
            return fail(Errc::invalid_argument, "exposure controller " + controller_->spec() +
                                                    " returned " + std::to_string(initial.size()) +
                                                    " requests for " + std::to_string(cameras_.size()) + " cameras");
    }
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        auto& camera = *cameras_[c];
        if (!camera.up)
            continue;
        const int slot = camera.slot().slot;
        if (slot >= int(rig_.cameras.size()))
            return fail(Errc::mismatch, "camera slot " + std::to_string(slot) + " is not in the rig");
        auto applied = camera.configure(rig_.cameras[std::size_t(slot)], initial[c]);
        if (!applied)
            return fail(Error(applied.error()).context(camera.who()));
        exposures_[c] = applied->exposureUs;
        gains_[c] = applied->gain;
        framePeriod_ = std::max(framePeriod_, camera.frameTime());
    }
    if (framePeriod_ <= hal::Nanos::zero())
        framePeriod_ = 33'333'333ns; // kernel-driven cameras only: a 30 Hz trigger (their own rate paces the waits)
    return ok();
}

// The longest control delay of the cameras up (1 when none is).
int Streamer::controlDelay() const
{
    int delay = 0;
    for (const auto& camera : cameras_)
        if (camera->up)
            delay = std::max(delay, camera->controlDelay());
    return delay > 0 ? delay : 1;
}

// The camera's frame count stays what it delivered up to here (a PL receiver's
// FRAME_COUNT is otherwise read only after the frame's exposure control, which
// skips a dropped camera), so the log, the camera table and the stats agree.
void Streamer::dropCamera(CameraPort& camera, const std::string& why, std::string& lost)
{
    camera.up = false;
    camera.state = CameraState::failed;
    ++camera.errors;
    camera.lastError = why;
    camera.release();
    lost += (lost.empty() ? "" : ", ") + std::to_string(camera.slot().slot);
    event("sensor_failures", "camera " + std::to_string(camera.slot().slot) + " failed after frame " +
                                 std::to_string(frames_) + ": " + why + "; dropped from the panorama");
}

Status Streamer::rebuildWithout(const std::string& lost)
{
    const double before = coverage();
    bool committed = false;
    if (auto s = rebuildLut("without camera " + lost, committed); !s)
        return s;
    char text[160];
    std::snprintf(text, sizeof text, "LUT rebuilt without camera %s: coverage %.4f -> %.4f", lost.c_str(), before,
                  coverage());
    event("lut_rebuilds", text);
    return ok();
}

Status Streamer::startReceivers()
{
    const CameraPort::Allocate allocate = [this](std::size_t bytes, const std::string& name) -> Result<hal::DmaBuffer*> {
        auto buffer = platform_.dma().allocate(bytes, name);
        if (!buffer)
            return fail(buffer.error());
        buffers_.push_back(std::move(*buffer));
        return buffers_.back().get();
    };
    for (auto& camera : cameras_)
        if (camera->up)
            if (auto s = camera->startReceiving(rig_.cameras[std::size_t(camera->slot().slot)], allocate); !s)
                return s;
    return ok();
}

// Cameras that are not up are left out of the LUT: their directions fall to the neighbours
// or stay black.
calib::Rig Streamer::workingRig() const
{
    calib::Rig working = rig_;
    working.cameras.clear();
    for (auto& camera : cameras_)
        if (camera->up)
            working.cameras.push_back(rig_.cameras[std::size_t(camera->slot().slot)]);
    return working;
}

Status Streamer::buildLut(const StreamConfig& config) { return luts_.build(workingRig(), config, maxK()); }

Status Streamer::uploadLut() { return luts_.upload(*stitcher_, maxK(), kSourceBlack, kSourceBits); }

int Streamer::maxK() const { return int(platform_.design().capability("max_contributions").value_or(1)); }

Status Streamer::buildAndLoadLut(const StreamConfig& config)
{
    if (auto s = buildLut(config); !s)
        return s;
    auto window = platform_.window("stitcher");
    if (!window)
        return fail(window.error());
    auto irq = platform_.irq("stitcher");
    stitcher_ = std::make_unique<drivers::StitcherDriver>(**window, irq ? *irq : nullptr, platform_.dma());
    if (auto s = uploadLut(); !s)
        return s;
    const std::uint32_t stride = drivers::StitcherDriver::framebufferStride(config.width);
    for (std::size_t i = 0; i < 2; ++i) {
        auto fb = platform_.dma().allocate(std::size_t(stride) * std::size_t(config.height),
                                           "framebuffer" + std::to_string(i));
        if (!fb)
            return fail(fb.error());
        framebuffers_[i] = fb->get();
        buffers_.push_back(std::move(*fb));
    }
    drivers::StitcherOutput output;
    output.framebuffers = framebuffers_;
    output.stride = stride;
    output.tonemap = config.tonemap;
    output.multibandLevels = config.multibandLevels;
    if (auto s = stitcher_->configureOutput(output); !s)
        return s;
    if (config.hdr) {
        drivers::StitcherHdr hdr;
        hdr.enable = true;
        if (config.response)
            hdr.inverseResponse = exposure::inverseResponseTable(*config.response, kSourceBits, kSourceBlack);
        if (auto s = stitcher_->configureHdr(hdr); !s)
            return s;
    }
    return buildViews();
}

Result<lut::Lut> Streamer::lut() const { return luts_.parsed(); }

Result<drivers::StitcherFrameStats> Streamer::frameStats()
{
    if (!stitcher_)
        return fail(Errc::refused, "no stitcher (streaming not started)");
    return stitcher_->frameStats();
}

// 1 / (exposure x gain) relative to the reference 10000 us at gain 1 of the
// cameras in the LUT (the ones up, slot order): the setting this frame was taken with.
Status Streamer::setInverseExposures()
{
    std::vector<double> inverse;
    for (std::size_t c = 0; c < cameras_.size(); ++c)
        if (cameras_[c]->up) {
            const double total = exposures_[c] * gains_[c];
            if (total <= 0)
                return fail(Errc::invalid_argument, "camera " + std::to_string(cameras_[c]->slot().slot) +
                                                        ": exposure x gain " + std::to_string(total) +
                                                        " is not positive; no HDR scale");
            inverse.push_back(10'000.0 / total);
        }
    return stitcher_->setInverseExposures(inverse);
}

Status Streamer::rebuildLut(const std::string& why, bool& committed)
{
    return time("LUT rebuild (" + why + ")", [&]() -> Status { return rebuildAllLuts(committed); });
}

Status Streamer::setBlend(lut::BlendMode blend)
{
    if (blend == config_.blend)
        return ok();
    const auto previous = config_.blend;
    config_.blend = blend;
    bool committed = false;
    if (auto s = rebuildLut(std::string("blend ") + std::string(lut::blendModeName(blend)), committed); !s) {
        if (!committed) // nothing uploaded: the old blend is still the stitcher's
            config_.blend = previous;
        return s;
    }
    return ok();
}

std::vector<std::pair<std::string, std::string>> Streamer::takeEvents()
{
    return std::exchange(events_, {});
}

void Streamer::event(const std::string& name, const std::string& message)
{
    count(name);
    events_.emplace_back(name, message);
}

Status Streamer::startFrameSync()
{
    auto window = platform_.window("sysid");
    if (!window)
        return fail(window.error());
    for (auto& camera : cameras_)
        if (camera->up)
            if (auto s = camera->startStreaming(); !s)
                return s;
    sysid_ = std::make_unique<drivers::SysidDriver>(**window);
    // The trigger period must leave every sensor time for a whole frame.
    auto period = sysid_->startFrameSync(framePeriod_, platform_.design().capability("axi_clock_hz").value_or(100'000'000));
    if (!period)
        return fail(period.error());
    framePeriod_ = *period;
    return ok();
}

std::string blendName(const StreamConfig& config)
{
    if (config.multibandLevels > 0)
        return "multiband:" + std::to_string(config.multibandLevels);
    return std::string(lut::blendModeName(config.blend));
}

Status parseBlend(std::string_view text, StreamConfig& config)
{
    constexpr unsigned kDefaultLevels = 4; // GigaEye II's pyramid
    const auto bad = [&] {
        return fail(Errc::invalid_argument, "--blend " + std::string(text) +
                                                ": expected nearest, feather, gaussian or multiband[:1..6]");
    };
    if (text == "multiband" || text.starts_with("multiband:")) {
        unsigned levels = kDefaultLevels;
        if (text != "multiband") {
            const std::string_view n = text.substr(10);
            if (n.size() != 1 || n[0] < '1' || n[0] > '6')
                return bad();
            levels = unsigned(n[0] - '0');
        }
        config.blend = lut::BlendMode::gaussian; // the contributions and their order; multiband.md
        config.multibandLevels = levels;
        return ok();
    }
    const auto mode = lut::blendModeFromName(text);
    if (!mode)
        return bad();
    config.blend = *mode;
    config.multibandLevels = 0;
    return ok();
}

const char* cameraStateName(CameraState state)
{
    switch (state) {
    case CameraState::up:
        return "up";
    case CameraState::failed:
        return "failed";
    case CameraState::absent:
        break;
    }
    return "absent";
}

std::vector<CameraStatus> Streamer::cameraStatus() const
{
    std::vector<CameraStatus> out;
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        const auto& camera = *cameras_[c];
        out.push_back({camera.slot().slot, camera.state, camera.up ? exposures_[c] : 0.0, camera.up ? gains_[c] : 0.0,
                       camera.frames, camera.errors, camera.lastError});
    }
    return out;
}

double Streamer::coverage() const
{
    const double total = double(config_.width) * double(config_.height);
    return total > 0 ? 1.0 - double(luts_.stats().uncoveredPixels) / total : 0.0;
}

Status Streamer::start(const StreamConfig& config)
{
    config_ = config;
    if (auto s = time("sensor configuration", [&] { return startSensors(config); }); !s)
        return s;
    if (auto s = time("receivers and DDR rings", [&] { return startReceivers(); }); !s)
        return s;
    if (auto s = time("LUT build and upload", [&] { return buildAndLoadLut(config); }); !s)
        return s;
    return time("frame sync and streaming on", [&] { return startFrameSync(); });
}

// Waits for the next frame sync and acquires every camera up (dropping those that stopped).
Status Streamer::nextFrameSync(hal::EventSource& irq)
{
    if (auto s = irq.enable(); !s)
        return s;
    if (auto waited = irq.wait(framePeriod_ * 3); !waited)
        return fail(Error(waited.error()).context("frame sync"));
    if (auto s = sysid_->acknowledgeFrameSync(); !s)
        return s;
    std::string lost;
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        auto& camera = *cameras_[c];
        if (!camera.up)
            continue;
        auto acquired = camera.acquire(framePeriod_, frames_ + 1);
        if (!acquired)
            return fail(acquired.error());
        if (acquired->dropped)
            dropCamera(camera, *acquired->dropped, lost);
        else if (acquired->exposure) { // what this frame was really exposed with
            exposures_[c] = acquired->exposure->exposureUs;
            gains_[c] = acquired->exposure->gain;
        }
    }
    if (!lost.empty())
        if (auto s = rebuildWithout(lost); !s)
            return s;
    return ok();
}

Status Streamer::frame(image::Image8& out)
{
    if (!sysid_ || !stitcher_)
        return fail(Errc::refused, "frame() before start()");
    auto irq = platform_.irq("sysid");
    if (!irq)
        return fail(irq.error());
    // A view moved (set view) whose LUT is ready: in from this frame on.
    if (auto s = swapPendingViews(); !s)
        return s;
    // A camera up whose receiver holds no frame yet (its first frame lost) is waited for, a
    // frame period at a time: its health check restarts the receive path and, after a few
    // periods without a frame, drops it; the panorama comes when every camera up has a frame.
    for (int period = 0;; ++period) {
        if (auto s = nextFrameSync(**irq); !s)
            return s;
        stitched_.clear(); // the cameras up and the frame each stitches from, read once a period
        const CameraPort* waiting = nullptr;
        for (std::size_t c = 0; c < cameras_.size() && !waiting; ++c) {
            const auto& camera = *cameras_[c];
            if (!camera.up)
                continue;
            auto address = camera.frameAddress();
            if (!address && address.error().code() != Errc::not_found)
                return fail(Error(address.error()).context(camera.who()));
            if (!address)
                waiting = &camera;
            else
                stitched_.push_back({c, *address, exposures_[c], gains_[c]});
        }
        if (!waiting)
            break;
        if (period >= kFirstFramePeriods)
            return fail(Errc::timeout, waiting->who() + ": no frame in " + std::to_string(period + 1) +
                                           " frame periods, and its health check did not drop it");
        if (auto s = checkHealth(frames_ + 1); !s)
            return s;
    }
    std::vector<std::uint64_t> sources;
    for (const Stitched& s : stitched_)
        sources.push_back(s.address);
    if (config_.hdr)
        if (auto s = setInverseExposures(); !s)
            return fail(Error(s.error()).context("HDR exposures"));
    if (auto s = stitcher_->stitch(sources, framePeriod_); !s) {
        // Errc::mismatch is the stitcher's LUT CRC check: reload and stitch again.
        if (s.error().code() != Errc::mismatch)
            return s;
        event("lut_crc_errors", s.error().message() + "; reloading the LUTs");
        // The failing job may be the panorama's or a view's: reload every one.
        if (auto r = uploadLut(); !r)
            return fail(Error(r.error()).context("LUT reload"));
        if (auto r = reloadViewLuts(); !r)
            return fail(Error(r.error()).context("LUT reload"));
        count("lut_reloads");
        if (auto again = stitcher_->stitch(sources, framePeriod_); !again)
            return fail(Error(again.error()).context("after reloading the LUT"));
    }
    const auto* fb = framebuffers_[stitcher_->lastFramebuffer()];
    if (auto s = const_cast<hal::DmaBuffer*>(fb)->syncForCpu(0, fb->size()); !s)
        return s;
    out.width = stitcher_->outputWidth();
    out.height = stitcher_->outputHeight();
    out.channels = 3;
    out.samples.resize(std::size_t(out.width) * std::size_t(out.height) * 3);
    for (int y = 0; y < out.height; ++y)
        std::memcpy(out.samples.data() + std::size_t(y) * std::size_t(out.width) * 3,
                    fb->cpu() + std::size_t(y) * stitcher_->outputStride(), std::size_t(out.width) * 3);
    ++frames_;
    if (auto s = checkHealth(frames_); !s)
        return s;
    return runExposureControl();
}

Result<SourceFrames> Streamer::lastSources() const
{
    SourceFrames out;
    out.index = frames_;
    out.bits = kSourceBits;
    out.black = kSourceBlack;
    for (const Stitched& s : stitched_) {
        const CameraPort& camera = *cameras_[s.camera];
        const int slot = camera.slot().slot;
        const auto& calibrated = rig_.cameras[std::size_t(slot)];
        const auto found = std::find_if(buffers_.begin(), buffers_.end(),
                                        [&](const auto& b) { return b->busAddress() == s.address; });
        if (found == buffers_.end())
            return fail(Errc::not_found, "camera " + std::to_string(slot) + ": frame at " + hex(s.address, 8) +
                                             " is in no ring slot of the streamer");
        hal::DmaBuffer& buffer = **found;
        if (auto synced = buffer.syncForCpu(0, buffer.size()); !synced)
            return fail(synced.error());
        out.cameras.push_back({slot, calibrated.width, calibrated.height,
                               drivers::CamrxDriver::minimumStride(calibrated.width, true), buffer.bytes(),
                               s.exposureUs, s.gain, camera.sourceFrameNumber()});
    }
    return out;
}

Status Streamer::checkHealth(std::uint64_t frame)
{
    std::string lost;
    for (auto& camera : cameras_) {
        if (!camera->up)
            continue;
        std::optional<std::string> dropped;
        if (auto s = camera->checkHealth(frame, dropped); !s)
            return s;
        if (dropped)
            dropCamera(*camera, *dropped, lost);
    }
    if (!lost.empty())
        return rebuildWithout(lost);
    return ok();
}

void Streamer::setExposureController(std::unique_ptr<ExposureController> controller)
{
    controller_ = std::move(controller);
    if (controller_ && !cameras_.empty())
        controller_->setControlDelay(controlDelay());
}

// Statistics of the frame just stitched, the controller's answer, and the
// new exposure/gain written (clamped by the driver) before the next frame sync.
Status Streamer::runExposureControl()
{
    stats_.assign(cameras_.size(), CameraFrameStats{});
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        auto& camera = *cameras_[c];
        auto& st = stats_[c];
        st.slot = camera.slot().slot;
        st.up = camera.up;
        if (!camera.up)
            continue;
        st.exposureUs = exposures_[c];
        st.gain = gains_[c];
        camera.readStatistics(st);
    }
    if (!controller_)
        return ok();
    const auto requests = controller_->update(frames_, stats_);
    if (requests.size() != stats_.size())
        return fail(Errc::invalid_argument, "exposure controller " + controller_->spec() + " returned " +
                                                std::to_string(requests.size()) + " requests for " +
                                                std::to_string(stats_.size()) + " cameras");
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        auto& camera = *cameras_[c];
        if (!camera.up)
            continue;
        auto change = camera.requestExposure(requests[c]);
        if (!change)
            return fail(change.error());
        if (change->exposureUs)
            exposures_[c] = *change->exposureUs;
        if (change->gain)
            gains_[c] = *change->gain;
    }
    return ok();
}

Status Streamer::stop()
{
    Status first = ok();
    for (auto& camera : cameras_)
        if (camera->up)
            if (auto s = camera->stop(); !s && first)
                first = s;
    return first;
}

} // namespace camhead::pipeline
