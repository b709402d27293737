// Streaming pipeline: sensor modes, receiver rings, LUT build and upload, frame-sync loop.
#include "camhead/pipeline/streamer.hpp"

#include "camhead/lut/lut_file.hpp"
#include "camhead/regs/panohead/sysid.hpp"

#include <chrono>
#include <cmath>
#include <cstring>

namespace camhead::pipeline {

namespace sysid = regs::panohead::sysid;
using namespace std::chrono_literals;

struct Streamer::Camera {
    const board::SensorSlot* slot = nullptr;
    std::unique_ptr<drivers::Imx219> sensor;
    std::unique_ptr<drivers::CamrxDriver> receiver;
    bool up = false;
    ExposureRequest requested{-1, -1}; // last request written (the driver may have clamped it)
};

Streamer::Streamer(platform::Platform& platform, BringupReport& bringup, calib::Rig rig)
    : platform_(platform), bringup_(bringup), rig_(std::move(rig))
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
    for (const auto& slot : board.sensors) {
        auto camera = std::make_unique<Camera>();
        camera->slot = &slot;
        const auto& probe = bringup_.sensors.at(std::size_t(&slot - board.sensors.data()));
        camera->up = !probe.error;
        cameras_.push_back(std::move(camera));
    }
    exposures_.assign(cameras_.size(), 0);
    gains_.assign(cameras_.size(), 0);
    // The controller's answer for frame 0 (no statistics yet) is the first exposure.
    std::vector<ExposureRequest> initial(cameras_.size(), ExposureRequest{config.exposureUs, config.gain});
    if (controller_) {
        stats_.assign(cameras_.size(), CameraFrameStats{});
        for (std::size_t c = 0; c < cameras_.size(); ++c) {
            stats_[c].slot = cameras_[c]->slot->slot;
            stats_[c].up = cameras_[c]->up;
        }
        initial = controller_->update(0, stats_);
        if (initial.size() != cameras_.size())
            return fail(Errc::invalid_argument, "exposure controller " + controller_->spec() +
                                                    " returned " + std::to_string(initial.size()) +
                                                    " requests for " + std::to_string(cameras_.size()) + " cameras");
    }
    for (auto& camera : cameras_) {
        if (!camera->up)
            continue;
        const auto& slot = *camera->slot;
        if (slot.slot >= int(rig_.cameras.size()))
            return fail(Errc::mismatch, "camera slot " + std::to_string(slot.slot) + " is not in the rig");
        const auto& calibrated = rig_.cameras[std::size_t(slot.slot)];
        drivers::Imx219Wiring wiring;
        auto bus = platform_.i2c(slot.bus);
        if (!bus)
            return fail(bus.error());
        wiring.bus = *bus;
        wiring.address = slot.address;
        if (!slot.mux.empty()) {
            if (!mux_) {
                const auto* desc = board.findMux(slot.mux);
                mux_ = std::make_unique<drivers::Pca9548>(**bus, desc->address);
            }
            wiring.mux = mux_.get();
            wiring.muxChannel = unsigned(slot.muxChannel);
        }
        camera->sensor = std::make_unique<drivers::Imx219>(wiring, platform_.clock());
        drivers::Imx219Mode mode;
        mode.width = calibrated.width;
        mode.height = calibrated.height;
        mode.binning2x2 = calibrated.width * 2 <= 3280;
        const std::string who = "camera " + std::to_string(slot.slot) + ": ";
        if (auto s = camera->sensor->configure(mode); !s)
            return fail(Error(s.error()).context(who));
        const auto& request = initial[std::size_t(&camera - cameras_.data())];
        auto exposure = camera->sensor->setExposureUs(request.exposureUs);
        if (!exposure)
            return fail(Error(exposure.error()).context(who));
        auto gain = camera->sensor->setGain(request.gain);
        if (!gain)
            return fail(Error(gain.error()).context(who));
        camera->requested = request;
        exposures_[std::size_t(slot.slot)] = *exposure;
        gains_[std::size_t(slot.slot)] = *gain;
        framePeriod_ = std::max(framePeriod_, hal::Nanos(std::int64_t(camera->sensor->frameTimeUs() * 1000)));
    }
    return ok();
}

Status Streamer::startReceivers()
{
    for (auto& camera : cameras_) {
        if (!camera->up)
            continue;
        const auto& calibrated = rig_.cameras[std::size_t(camera->slot->slot)];
        auto window = platform_.window(camera->slot->receiver);
        if (!window)
            return fail(window.error());
        camera->receiver = std::make_unique<drivers::CamrxDriver>(**window);
        drivers::CamrxConfig config;
        config.width = calibrated.width;
        config.height = calibrated.height;
        config.bayer = true;
        const std::size_t slotBytes = std::size_t(drivers::CamrxDriver::minimumStride(config.width, true)) *
                                      std::size_t(config.height);
        for (std::size_t i = 0; i < 3; ++i) {
            auto buffer = platform_.dma().allocate(slotBytes, camera->slot->receiver + ".ring" + std::to_string(i));
            if (!buffer)
                return fail(buffer.error());
            config.ring[i] = buffer->get();
            buffers_.push_back(std::move(*buffer));
        }
        if (auto s = camera->receiver->configure(config); !s)
            return s;
        if (auto s = camera->receiver->enable(true); !s)
            return s;
    }
    return ok();
}

Status Streamer::buildAndLoadLut(const StreamConfig& config)
{
    // Cameras that did not come up are left out of the LUT: their directions
    // fall to the neighbours or stay black.
    calib::Rig working = rig_;
    working.cameras.clear();
    for (auto& camera : cameras_)
        if (camera->up)
            working.cameras.push_back(rig_.cameras[std::size_t(camera->slot->slot)]);
    if (working.cameras.empty())
        return fail(Errc::refused, "no camera came up; nothing to stitch");
    auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(config.projection, config.width, config.height));
    if (!grid)
        return fail(grid.error());
    lut::BuildOptions options;
    options.blend = config.blend;
    options.k = config.k;
    options.maxK = int(platform_.design().capability("max_contributions").value_or(1));
    auto built = lut::buildLut(working, *grid, options);
    if (!built)
        return fail(built.error());
    lutStats_ = built->stats;
    auto bytes = lut::serializeLut(built->lut);
    if (!bytes)
        return fail(bytes.error());
    lutBytes_ = bytes->size();
    auto window = platform_.window("stitcher");
    if (!window)
        return fail(window.error());
    auto irq = platform_.irq("stitcher");
    stitcher_ = std::make_unique<drivers::StitcherDriver>(**window, irq ? *irq : nullptr, platform_.dma());
    if (auto s = stitcher_->loadLut(*bytes, unsigned(options.maxK)); !s)
        return s;
    const auto& first = working.cameras.front();
    if (auto s = stitcher_->configureSources({first.width, first.height,
                                              drivers::CamrxDriver::minimumStride(first.width, true), 64, 10});
        !s)
        return s;
    const std::uint32_t stride = (std::uint32_t(config.width) * 3 + 63) / 64 * 64;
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
    return stitcher_->configureOutput(output);
}

Status Streamer::startFrameSync()
{
    auto window = platform_.window("sysid");
    if (!window)
        return fail(window.error());
    auto& sys = **window;
    const std::uint64_t hz = platform_.design().capability("axi_clock_hz").value_or(100'000'000);
    // The trigger period must leave every sensor time for a whole frame.
    const auto ticks = std::uint64_t(framePeriod_.count()) * hz / 1'000'000'000 + 1000;
    for (auto& camera : cameras_)
        if (camera->up)
            if (auto s = camera->sensor->setStreaming(true); !s)
                return s;
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {sysid::FSYNC_PERIOD::offset, std::uint32_t(ticks)},
        {sysid::IRQ_STATUS::offset, 0xffffffffu},
        {sysid::IRQ_MASK::offset, sysid::IRQ_MASK::FRAME_SYNC::mask},
        {sysid::CTRL::offset, sysid::CTRL::IRQ_ENABLE::make(1)},
        {sysid::FSYNC_CTRL::offset, sysid::FSYNC_CTRL::ENABLE::make(1)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = sys.write32(offset, value); !s)
            return s;
    framePeriod_ = hal::Nanos(std::int64_t(ticks * 1'000'000'000 / hz));
    return ok();
}

Status Streamer::start(const StreamConfig& config)
{
    if (auto s = time("sensor configuration", [&] { return startSensors(config); }); !s)
        return s;
    if (auto s = time("receivers and DDR rings", [&] { return startReceivers(); }); !s)
        return s;
    if (auto s = time("LUT build and upload", [&] { return buildAndLoadLut(config); }); !s)
        return s;
    return time("frame sync and streaming on", [&] { return startFrameSync(); });
}

Status Streamer::frame(image::Image8& out)
{
    auto irq = platform_.irq("sysid");
    if (!irq)
        return fail(irq.error());
    if (auto s = (*irq)->enable(); !s)
        return s;
    if (auto waited = (*irq)->wait(framePeriod_ * 3); !waited)
        return fail(Error(waited.error()).context("frame sync"));
    auto sys = platform_.window("sysid");
    if (auto s = (*sys)->write32(sysid::IRQ_STATUS::offset, sysid::IRQ_STATUS::FRAME_SYNC::mask); !s)
        return s;
    std::vector<std::uint64_t> sources;
    for (auto& camera : cameras_) {
        if (!camera->up)
            continue;
        auto address = camera->receiver->lastFrameAddress();
        if (!address)
            return fail(Error(address.error()).context("camera " + std::to_string(camera->slot->slot)));
        sources.push_back(*address);
    }
    if (auto s = stitcher_->stitch(sources, framePeriod_); !s)
        return s;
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
    return runExposureControl();
}

void Streamer::setExposureController(std::unique_ptr<ExposureController> controller)
{
    controller_ = std::move(controller);
}

// Statistics of the frame just stitched, the controller's answer, and the
// new exposure/gain written (clamped by the driver) before the next frame sync.
Status Streamer::runExposureControl()
{
    stats_.assign(cameras_.size(), CameraFrameStats{});
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
        auto& camera = *cameras_[c];
        auto& st = stats_[c];
        st.slot = camera.slot->slot;
        st.up = camera.up;
        if (!camera.up)
            continue;
        st.exposureUs = exposures_[c];
        st.gain = gains_[c];
        if (auto count = camera.receiver->frameCount())
            st.frameCount = *count;
        if (auto read = camera.receiver->readStatistics()) {
            st.statsValid = true;
            st.statFrame = read->frame;
            st.mean = read->mean;
            st.clipHigh = read->clipHigh;
            st.clipLow = read->clipLow;
            st.histogram = read->histogram;
        }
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
        const std::string who = "camera " + std::to_string(camera.slot->slot) + ": ";
        if (requests[c].exposureUs != camera.requested.exposureUs) {
            camera.requested.exposureUs = requests[c].exposureUs;
            auto set = camera.sensor->setExposureUs(requests[c].exposureUs);
            if (!set)
                return fail(Error(set.error()).context(who));
            exposures_[c] = *set;
        }
        if (requests[c].gain != camera.requested.gain) {
            camera.requested.gain = requests[c].gain;
            auto set = camera.sensor->setGain(requests[c].gain);
            if (!set)
                return fail(Error(set.error()).context(who));
            gains_[c] = *set;
        }
    }
    return ok();
}

Status Streamer::stop()
{
    Status first = ok();
    for (auto& camera : cameras_)
        if (camera->up && camera->sensor)
            if (auto s = camera->sensor->setStreaming(false); !s && first)
                first = s;
    return first;
}

} // namespace camhead::pipeline
