// The hdmi frame sink: drivers on the platform's bus and windows, hot-plug per frame, PNG of the capture.
#include "camhead/output/sinks.hpp"

#include "camhead/platform/emu_head.hpp"

#include <cstdio>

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
            return fail(grid.error().context(spec_ + ": "));
        grid_ = std::make_unique<lut::PanoramaGrid>(*grid);
        output_ = std::make_unique<HdmiOutput>(
            HdmiHardware{adv_.get(), vtc_.get(), scanout_.get(), &platform_.dma()}, config_,
            options_.note);
        if (auto s = output_->start(); !s)
            return fail(s.error().context(spec_ + ": "));
        return ok();
    }

    Status write(const image::Image8& frame, std::uint64_t index) override
    {
        if (auto s = output_->poll(); !s)
            return fail(s.error().context(spec_ + ": "));
        lastIndex_ = index;
        return output_->present(frame, *grid_);
    }

    Status close() override
    {
        if (!output_)
            return ok();
        Status status = writeCapture();
        if (auto s = output_->stop(); !s && status)
            status = fail(s.error().context(spec_ + ": "));
        output_.reset();
        return status;
    }

private:
    Status writeCapture()
    {
        auto* head = dynamic_cast<platform::EmuHead*>(&platform_);
        if (captureDir_.empty() || !head || !head->hdmiSink())
            return ok();
        const auto& frames = head->hdmiSink()->frames();
        if (frames.empty()) {
            if (options_.note)
                options_.note(spec_ + ": no frame reached the monitor (" +
                              head->hdmiSink()->lastBlankReason() + ")");
            return ok();
        }
        const auto& pixels = frames.back().pixels;
        auto img = framebufferToImage(pixels.bytes, pixels.width, pixels.height,
                                      static_cast<drivers::ScanoutFormat>(pixels.format));
        if (!img)
            return fail(img.error().context(spec_ + ": "));
        std::error_code ec;
        std::filesystem::create_directories(captureDir_, ec);
        char name[32];
        std::snprintf(name, sizeof name, "hdmi-%04llu.png",
                      static_cast<unsigned long long>(lastIndex_));
        const auto file = captureDir_ / name;
        if (auto s = image::writePng(file, *img); !s)
            return fail(s.error().context(spec_ + ": "));
        if (options_.note)
            options_.note("wrote " + file.string() + " (HDMI capture, " +
                          frames.back().timing.describe() + ")");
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
    std::uint64_t lastIndex_ = 0;
};

} // namespace

Result<std::unique_ptr<pipeline::FrameSink>> makeHdmiSink(platform::Platform& platform,
                                                          const std::string& argument,
                                                          const pipeline::SinkOptions& options)
{
    const std::string spec = argument.empty() ? "hdmi" : "hdmi:" + argument;
    if (!platform.board().hdmi)
        return fail(Errc::refused, spec + ": board " + platform.board().name +
                                       " has no \"hdmi\" section (no transmitter wired)");
    HdmiOutputConfig config;
    config.mode.maxPixelClockKhz = drivers::Adv7511::maxPixelClockKhz;
    std::filesystem::path captureDir;
    std::size_t start = 0;
    while (start < argument.size()) {
        auto end = argument.find(',', start);
        if (end == std::string::npos)
            end = argument.size();
        const std::string item = argument.substr(start, end - start);
        start = end + 1;
        if (item == "letterbox") {
            config.fit = FitMode::letterbox;
        } else if (item == "crop") {
            config.fit = FitMode::crop;
        } else if (item.starts_with("capture=")) {
            captureDir = item.substr(8);
        } else if (auto timing = timingByName(item); timing) {
            config.mode.configured = item;
        } else {
            return fail(Errc::parse, spec + ": \"" + item + "\" is not a mode (" +
                                         timing.error().message() +
                                         "), letterbox, crop or capture=DIR");
        }
    }
    return std::unique_ptr<pipeline::FrameSink>(
        new HdmiSink(platform, spec, std::move(config), std::move(captureDir), options));
}

Status registerOutputSinks(platform::Platform& platform)
{
    return pipeline::registerSink(
        "hdmi", "hdmi[:MODE,letterbox|crop,capture=DIR]  HDMI out through the ADV7511 (EDID mode)",
        [&platform](const std::string& argument, const pipeline::SinkOptions& options) {
            return makeHdmiSink(platform, argument, options);
        });
}

} // namespace camhead::output
