// The hdmi frame sink: drivers on the platform's bus and windows, hot-plug per frame, PNG of the capture.
#include "camhead/output/sinks.hpp"

#include "camhead/base/file_io.hpp"
#include "camhead/output/uvc_stream.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace camhead::output {

namespace {

class HdmiSink final : public pipeline::FrameSink {
public:
    HdmiSink(platform::Platform& platform, std::string spec, HdmiOutputConfig config,
             std::filesystem::path captureDir, pipeline::SinkOptions options)
        : platform_(platform), spec_(std::move(spec)), config_(std::move(config)),
          captureDir_(std::move(captureDir)), options_(std::move(options))
    {
    }

    const std::string& spec() const override { return spec_; }

    Status open(int width, int height, double) override
    {
        const auto& desc = *platform_.board().hdmi;
        auto bus = platform_.i2c(desc.bus);
        auto vtcWindow = platform_.window("vtc");
        auto scanoutWindow = platform_.window("scanout");
        if (!bus || !vtcWindow || !scanoutWindow)
            return fail(Errc::not_found, spec_ + ": the board has no I2C bus \"" + desc.bus +
                                             "\" or no vtc/scanout window");
        drivers::Adv7511Wiring wiring{*bus, desc.address, desc.edidAddress};
        if (const auto* line = platform_.board().findGpio(desc.hpdGpio)) {
            hal::GpioRequest request{line->chip, line->line, hal::GpioDirection::input,
                                     line->activeLow, 0, "camhead-hdmi-hpd"};
            auto hpd = platform_.gpio().request(request);
            if (!hpd)
                return fail(hpd.error().context(spec_ + ": HPD line: "));
            hpd_ = std::move(*hpd);
            wiring.hotPlug = hpd_.get();
        }
        adv_ = std::make_unique<drivers::Adv7511>(wiring, platform_.clock());
        vtc_ = std::make_unique<drivers::VtcDriver>(**vtcWindow, platform_.clock());
        scanout_ = std::make_unique<drivers::ScanoutDriver>(**scanoutWindow);
        auto gridParams = lut::PanoramaGrid::defaults(lut::GridType::equirect, width, height);
        auto grid = lut::PanoramaGrid::create(gridParams);
        if (!grid)
            return fail(grid.error().context(spec_));
        grid_ = std::make_unique<lut::PanoramaGrid>(*grid);
        output_ = std::make_unique<HdmiOutput>(
            HdmiHardware{adv_.get(), vtc_.get(), scanout_.get(), &platform_.dma()}, config_,
            options_.note);
        if (auto s = output_->start(); !s)
            return fail(s.error().context(spec_));
        return ok();
    }

    Status write(const image::Image8& frame, std::uint64_t index) override
    {
        if (auto s = output_->poll(); !s)
            return fail(s.error().context(spec_));
        lastIndex_ = index;
        if (!config_.viewNames.empty()) { // shown with the views (writeViews, right after)
            panorama_ = &frame;
            return ok();
        }
        return output_->present(frame, *grid_);
    }

    Status writeViews(const std::vector<pipeline::ViewFrame>& views, std::uint64_t) override
    {
        if (config_.viewNames.empty() || !panorama_)
            return ok();
        std::vector<const image::Image8*> tiles;
        for (const auto& name : config_.viewNames) {
            const auto found = std::find_if(views.begin(), views.end(), [&](const auto& v) { return v.name == name; });
            if (found == views.end())
                return fail(Errc::not_found, spec_ + ": no view '" + name + "' (camheadd --view names them)");
            tiles.push_back(&found->frame);
        }
        const auto* panorama = std::exchange(panorama_, nullptr);
        return output_->presentViews(*panorama, tiles);
    }

    Status close() override
    {
        if (!output_)
            return ok();
        Status status = writeCapture();
        if (auto s = output_->stop(); !s && status)
            status = fail(s.error().context(spec_));
        output_.reset();
        return status;
    }

private:
    Status writeCapture()
    {
        auto* capture = platform_.hdmiCapture();
        if (captureDir_.empty() || !capture)
            return ok();
        const auto frame = capture->lastFrame();
        if (!frame) {
            if (options_.note)
                options_.note(spec_ + ": no frame reached the monitor (" + capture->lastBlankReason() + ")");
            return ok();
        }
        auto img = framebufferToImage(frame->bytes, frame->width, frame->height,
                                      static_cast<drivers::ScanoutFormat>(frame->format));
        if (!img)
            return fail(img.error().context(spec_));
        std::error_code ec;
        std::filesystem::create_directories(captureDir_, ec);
        char name[32];
        std::snprintf(name, sizeof name, "hdmi-%04llu.png",
                      static_cast<unsigned long long>(lastIndex_));
        const auto file = captureDir_ / name;
        if (auto s = pipeline::savePng(file, *img); !s)
            return fail(s.error().context(spec_));
        if (options_.note)
            options_.note("wrote " + file.string() + " (HDMI capture, " + frame->timing + ")");
        return ok();
    }

    platform::Platform& platform_;
    std::string spec_;
    HdmiOutputConfig config_;
    std::filesystem::path captureDir_;
    pipeline::SinkOptions options_;
    std::unique_ptr<hal::GpioLine> hpd_;
    std::unique_ptr<drivers::Adv7511> adv_;
    std::unique_ptr<drivers::VtcDriver> vtc_;
    std::unique_ptr<drivers::ScanoutDriver> scanout_;
    std::unique_ptr<lut::PanoramaGrid> grid_;
    std::unique_ptr<HdmiOutput> output_;
    const image::Image8* panorama_ = nullptr; // hdmi:views=: this frame's, until its views come
    std::uint64_t lastIndex_ = 0;
};

} // namespace

namespace {

// The comma-separated items of an output argument, in order.
std::vector<std::string> specItems(const std::string& argument)
{
    std::vector<std::string> items;
    std::size_t start = 0;
    while (start < argument.size()) {
        auto end = argument.find(',', start);
        if (end == std::string::npos)
            end = argument.size();
        items.push_back(argument.substr(start, end - start));
        start = end + 1;
    }
    return items;
}

struct HdmiSpec {
    HdmiOutputConfig config;
    std::filesystem::path captureDir;
};

Result<HdmiSpec> parseHdmiSpec(const std::string& spec, const std::string& argument)
{
    HdmiSpec parsed;
    parsed.config.mode.maxPixelClockKhz = drivers::Adv7511::maxPixelClockKhz;
    bool views = false;
    for (const auto& item : specItems(argument)) {
        if (views) { // views=NAME,NAME,... is the last item: the rest are names
            parsed.config.viewNames.push_back(item);
            continue;
        }
        if (item.starts_with("views=")) {
            views = true;
            parsed.config.viewNames.push_back(item.substr(6));
        } else if (item == "letterbox") {
            parsed.config.fit = FitMode::letterbox;
        } else if (item == "crop") {
            parsed.config.fit = FitMode::crop;
        } else if (item.starts_with("capture=")) {
            if (item.size() == 8)
                return fail(Errc::parse, spec + ": capture= needs a directory");
            parsed.captureDir = item.substr(8);
        } else if (auto timing = timingByName(item); timing) {
            parsed.config.mode.configured = item;
        } else {
            return fail(Errc::parse, spec + ": \"" + item + "\" is not a mode (" + timing.error().message() +
                                         "), letterbox, crop, capture=DIR or views=NAME,...");
        }
    }
    for (const auto& name : parsed.config.viewNames)
        if (name.empty())
            return fail(Errc::parse, spec + ": views= needs the names of camheadd --view views, comma-separated");
    return parsed;
}

} // namespace

Result<std::unique_ptr<pipeline::FrameSink>> makeHdmiSink(platform::Platform& platform,
                                                          const std::string& argument,
                                                          const pipeline::SinkOptions& options)
{
    const std::string spec = argument.empty() ? "hdmi" : "hdmi:" + argument;
    if (!platform.board().hdmi)
        return fail(Errc::refused, spec + ": board " + platform.board().name +
                                       " has no \"hdmi\" section (no transmitter wired)");
    auto parsed = parseHdmiSpec(spec, argument);
    if (!parsed)
        return fail(parsed.error());
    return std::unique_ptr<pipeline::FrameSink>(new HdmiSink(platform, spec, std::move(parsed->config),
                                                             std::move(parsed->captureDir), options));
}

namespace {

// RGB888 frame scaled (letterboxed) to the committed UVC size.
image::Image8 scaleTo(const image::Image8& frame, int width, int height)
{
    std::vector<std::uint8_t> xrgb(static_cast<std::size_t>(width) * height * 4);
    Framebuffer fb{xrgb, width, height, static_cast<std::uint32_t>(width) * 4};
    const auto plan = planFit(frame.width, frame.height, width, height, FitMode::letterbox);
    drawScaled(frame, plan.source, fb, plan.destination);
    return framebufferToImage(xrgb, width, height, drivers::ScanoutFormat::xrgb8888).value();
}

class UvcSink final : public pipeline::FrameSink {
public:
    UvcSink(std::string spec, UvcGadgetConfig config, std::string device,
            std::filesystem::path configfs, bool fakeTree, std::filesystem::path captureDir,
            pipeline::SinkOptions options)
        : spec_(std::move(spec)), config_(std::move(config)), device_(std::move(device)),
          configfs_(std::move(configfs)), fakeTree_(fakeTree), captureDir_(std::move(captureDir)),
          options_(std::move(options))
    {
    }

    const std::string& spec() const override { return spec_; }
    void ownTree(bool owned) { ownsTree_ = owned; }

    Status open(int, int, double) override
    {
        if (fakeTree_) {
            std::error_code ec;
            std::filesystem::create_directories(configfs_, ec);
        }
        if (auto s = setupUvcGadget(configfs_, config_); !s)
            return fail(s.error().context(spec_));
        gadgetUp_ = true;
        if (device_.empty()) {
            auto host = std::make_unique<EmuUvcEndpoint>();
            emuHost_ = host.get();
            endpoint_ = std::move(host);
        } else {
            auto node = openLinuxUvcEndpoint(device_);
            if (!node)
                return fail(node.error().context(spec_));
            endpoint_ = std::move(*node);
        }
        streamer_ = std::make_unique<UvcStreamer>(*endpoint_, config_);
        if (emuHost_) { // the emulated host: probe the default, commit it, stream
            UvcStreamingControl wanted;
            wanted.formatIndex = 1;
            wanted.frameIndex = 1;
            wanted.frameInterval = config_.formats.front().frames.front().intervals.front();
            emuHost_->hostSet(0x01, wanted);
            emuHost_->hostSet(0x02, wanted);
            UvcEvent on;
            on.kind = UvcEvent::Kind::streamOn;
            emuHost_->push(on);
        }
        return ok();
    }

    Status write(const image::Image8& frame, std::uint64_t index) override
    {
        if (auto s = streamer_->handleEvents(); !s)
            return fail(s.error().context(spec_));
        for (; noted_ < streamer_->notes().size(); ++noted_)
            if (options_.note)
                options_.note(streamer_->notes()[noted_]);
        if (!streamer_->streaming())
            return ok();
        const auto& c = streamer_->committed();
        const auto& size = config_.formats.at(c.formatIndex - 1).frames.at(c.frameIndex - 1);
        if (auto s = streamer_->pushFrame(scaleTo(frame, size.width, size.height)); !s)
            return fail(s.error().context(spec_));
        if (emuHost_)
            for (auto& payload : emuHost_->hostReceive()) {
                last_ = std::move(payload);
                lastIndex_ = index;
            }
        return ok();
    }

    Status close() override
    {
        Status status = ok();
        if (emuHost_ && !captureDir_.empty() && !last_.empty()) {
            std::error_code ec;
            std::filesystem::create_directories(captureDir_, ec);
            char name[32];
            std::snprintf(name, sizeof name, "uvc-%04llu.%s", static_cast<unsigned long long>(lastIndex_),
                          config_.formats.front().format == UvcFormat::mjpeg ? "jpg" : "yuv");
            const auto file = captureDir_ / name;
            if (auto s = writeFileAtomic(file.string(), last_); !s)
                status = fail(s.error().context(spec_));
            else if (options_.note)
                options_.note("wrote " + file.string() + " (UVC payload as the host received it)");
        }
        if (streamer_ && streamer_->streaming() && emuHost_) {
            UvcEvent off;
            off.kind = UvcEvent::Kind::streamOff;
            emuHost_->push(off);
            (void)streamer_->handleEvents();
        }
        streamer_.reset();
        endpoint_.reset();
        if (gadgetUp_) {
            gadgetUp_ = false;
            if (auto s = teardownUvcGadget(configfs_, config_.name, fakeTree_); !s && status)
                status = fail(s.error().context(spec_));
            // Only the tree camheadd made for itself (the temp-dir default) goes: a directory the
            // user named with configfs= keeps everything but the gadget teardown removed.
            if (fakeTree_ && ownsTree_) {
                std::error_code ec;
                std::filesystem::remove_all(configfs_, ec);
            }
        }
        return status;
    }

private:
    std::string spec_;
    UvcGadgetConfig config_;
    std::string device_;
    std::filesystem::path configfs_;
    bool fakeTree_;
    bool ownsTree_ = false; // configfs_ is camheadd's own temporary tree
    std::filesystem::path captureDir_;
    pipeline::SinkOptions options_;
    std::unique_ptr<UvcEndpoint> endpoint_;
    EmuUvcEndpoint* emuHost_ = nullptr;
    std::unique_ptr<UvcStreamer> streamer_;
    bool gadgetUp_ = false;
    std::size_t noted_ = 0;
    std::vector<std::uint8_t> last_;
    std::uint64_t lastIndex_ = 0;
};

} // namespace

namespace {

struct UvcSpec {
    UvcGadgetConfig config;
    UvcFormat format = UvcFormat::mjpeg;
    std::string device;
    std::filesystem::path configfs = "/sys/kernel/config";
    bool configfsGiven = false;
    std::filesystem::path captureDir;
};

Result<UvcSpec> parseUvcSpec(const std::string& spec, const std::string& argument)
{
    UvcSpec parsed;
    for (const auto& item : specItems(argument)) {
        const auto eq = item.find('=');
        if (eq != std::string::npos && eq + 1 == item.size())
            return fail(Errc::parse, spec + ": " + item + " needs a value");
        if (item == "mjpeg")
            parsed.format = UvcFormat::mjpeg;
        else if (item == "yuyv")
            parsed.format = UvcFormat::yuyv;
        else if (item.starts_with("device="))
            parsed.device = item.substr(7);
        else if (item.starts_with("configfs=")) {
            parsed.configfs = item.substr(9);
            parsed.configfsGiven = true;
        } else if (item.starts_with("udc="))
            parsed.config.udc = item.substr(4);
        else if (item.starts_with("capture="))
            parsed.captureDir = item.substr(8);
        else
            return fail(Errc::parse, spec + ": \"" + item +
                                         "\" is not device=, mjpeg, yuyv, configfs=, udc= or capture=");
    }
    return parsed;
}

} // namespace

Result<std::unique_ptr<pipeline::FrameSink>> makeUvcSink(platform::Platform& platform,
                                                         const std::string& argument,
                                                         const pipeline::SinkOptions& options)
{
    const std::string spec = argument.empty() ? "uvc" : "uvc:" + argument;
    auto parsed = parseUvcSpec(spec, argument);
    if (!parsed)
        return fail(parsed.error());
    const bool emulated = platform.emulated() && parsed->device.empty();
    if (!emulated && parsed->device.empty())
        return fail(Errc::invalid_argument,
                    spec + ": give device=/dev/videoN, the video node of the bound uvc function");
    if (emulated && !parsed->configfsGiven)
        parsed->configfs = std::filesystem::temp_directory_path() /
                           ("camhead-uvc-configfs-" + std::to_string(::getpid()));
    parsed->config.formats = {{parsed->format, {{1280, 720, {333333, 666666}}, {640, 360, {333333, 666666}}}}};
    auto sink = std::make_unique<UvcSink>(spec, std::move(parsed->config), parsed->device, parsed->configfs,
                                          emulated, std::move(parsed->captureDir), options);
    sink->ownTree(emulated && !parsed->configfsGiven);
    return std::unique_ptr<pipeline::FrameSink>(std::move(sink));
}

Result<std::vector<std::filesystem::path>> checkOutputSpec(const std::string& kind, const std::string& argument)
{
    const std::string spec = argument.empty() ? kind : kind + ":" + argument;
    std::vector<std::filesystem::path> dirs;
    if (kind == "hdmi") {
        auto parsed = parseHdmiSpec(spec, argument);
        if (!parsed)
            return fail(parsed.error());
        if (!parsed->captureDir.empty())
            dirs.push_back(parsed->captureDir);
    } else if (kind == "uvc") {
        auto parsed = parseUvcSpec(spec, argument);
        if (!parsed)
            return fail(parsed.error());
        if (!parsed->captureDir.empty())
            dirs.push_back(parsed->captureDir);
        if (parsed->configfsGiven)
            dirs.push_back(parsed->configfs);
    }
    return dirs;
}

namespace {
const char* const hdmiUsage = "hdmi[:MODE,letterbox|crop,capture=DIR,views=NAME,...]  HDMI out through the ADV7511 "
                              "(EDID mode); views= (last): the panorama on top, these --view views below from "
                              "their own framebuffers";
const char* const uvcUsage = "uvc[:device=/dev/videoN,mjpeg|yuyv,udc=NAME,capture=DIR]  USB webcam (UVC gadget)";
} // namespace

std::vector<std::string> outputSinkUsage() { return {hdmiUsage, uvcUsage}; }

Status registerOutputSinks(platform::Platform& platform)
{
    auto status = pipeline::registerSink(
        "hdmi", hdmiUsage,
        [&platform](const std::string& argument, const pipeline::SinkOptions& options) {
            return makeHdmiSink(platform, argument, options);
        });
    if (!status)
        return status;
    return pipeline::registerSink(
        "uvc", uvcUsage,
        [&platform](const std::string& argument, const pipeline::SinkOptions& options) {
            return makeUvcSink(platform, argument, options);
        });
}

} // namespace camhead::output
