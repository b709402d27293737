// HDMI output bring-up, hot-plug handling and frame presentation over the ADV7511, VTC and scan-out drivers.
#include "camhead/output/hdmi_output.hpp"

namespace camhead::output {

drivers::VtcTiming toVtcTiming(const VideoTiming& t)
{
    auto u = [](int v) { return static_cast<std::uint32_t>(v); };
    return {u(t.hActive),  u(t.hFrontPorch), u(t.hSync),  u(t.hBackPorch),    u(t.vActive),
            u(t.vFrontPorch), u(t.vSync),    u(t.vBackPorch), t.pixelClockKhz, t.hsyncPositive,
            t.vsyncPositive};
}

Result<image::Image8> framebufferToImage(std::span<const std::uint8_t> bytes, int width, int height,
                                         drivers::ScanoutFormat format)
{
    const std::size_t bpp = drivers::bytesPerPixel(format);
    const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    if (width <= 0 || height <= 0 || bytes.size() != pixels * bpp)
        return fail(Errc::invalid_argument,
                    "captured frame: " + std::to_string(bytes.size()) + " bytes do not hold " +
                        std::to_string(width) + "x" + std::to_string(height) + " pixels of " +
                        std::to_string(bpp) + " bytes");
    image::Image8 img{width, height, 3, std::vector<std::uint8_t>(pixels * 3)};
    auto clamp8 = [](double v) {
        return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v + 0.5));
    };
    for (std::size_t i = 0; i < pixels; ++i) {
        std::uint8_t* out = &img.samples[i * 3];
        const std::uint8_t* in = &bytes[i * bpp];
        switch (format) {
        case drivers::ScanoutFormat::rgb888: out[0] = in[0]; out[1] = in[1]; out[2] = in[2]; break;
        case drivers::ScanoutFormat::xrgb8888: out[0] = in[2]; out[1] = in[1]; out[2] = in[0]; break;
        case drivers::ScanoutFormat::mono8: out[0] = out[1] = out[2] = in[0]; break;
        case drivers::ScanoutFormat::yuyv: {
            // Y0 U Y1 V per pixel pair; full-range BT.601.
            const std::size_t pair = i & ~std::size_t{1};
            const double y = bytes[i * 2];
            const double u = bytes[pair * 2 + 1] - 128.0, v = bytes[pair * 2 + 3] - 128.0;
            out[0] = clamp8(y + 1.402 * v);
            out[1] = clamp8(y - 0.344136 * u - 0.714136 * v);
            out[2] = clamp8(y + 1.772 * u);
            break;
        }
        }
    }
    return img;
}

HdmiOutput::HdmiOutput(const HdmiHardware& hardware, HdmiOutputConfig config, Log log)
    : hw_(hardware), config_(std::move(config)), log_(std::move(log))
{
}

void HdmiOutput::note(const std::string& text) const
{
    if (log_)
        log_("hdmi: " + text);
}

Status HdmiOutput::start()
{
    if (!hw_.transmitter || !hw_.vtc || !hw_.scanout || !hw_.memory)
        return fail(Errc::invalid_argument, "hdmi: transmitter, VTC, scan-out and memory must be wired");
    auto id = hw_.transmitter->identify();
    if (!id)
        return fail(id.error().context("hdmi: "));
    auto sense = hw_.transmitter->sense();
    if (!sense)
        return fail(sense.error().context("hdmi: "));
    (void)hw_.transmitter->takeHotPlugEvent();
    if (!sense->hotPlug) {
        note("no monitor attached; waiting for hot-plug");
        return ok();
    }
    return bringUp();
}

Status HdmiOutput::allocate(const VideoTiming& timing)
{
    const std::uint32_t stride = drivers::minimumStride(timing.width(), drivers::ScanoutFormat::xrgb8888);
    const std::size_t size = static_cast<std::size_t>(stride) * static_cast<std::size_t>(timing.height());
    if (buffers_[0] && buffers_[0]->size() >= size && stride_ == stride)
        return ok();
    for (int i = 0; i < 2; ++i) {
        buffers_[i].reset();
        auto buffer = hw_.memory->allocate(size, "hdmi-fb" + std::to_string(i));
        if (!buffer)
            return fail(buffer.error().context("hdmi framebuffer " + std::to_string(i) + ": "));
        buffers_[i] = std::move(*buffer);
        std::fill(buffers_[i]->bytes().begin(), buffers_[i]->bytes().end(), std::uint8_t{0});
    }
    stride_ = stride;
    return ok();
}

Status HdmiOutput::bringUp()
{
    auto& tx = *hw_.transmitter;
    if (auto s = tx.powerUp(); !s)
        return fail(s.error().context("hdmi: "));
    edid_.reset();
    if (auto bytes = tx.readEdid(); !bytes) {
        note("EDID unreadable (" + bytes.error().message() + "); using the safe fallback mode");
    } else if (auto parsed = parseEdid(*bytes); !parsed) {
        note("EDID rejected (" + parsed.error().message() + "); using the safe fallback mode");
    } else {
        edid_ = std::move(*parsed);
        note("monitor " + edid_->manufacturer + " '" + edid_->monitorName + "'");
    }
    auto choice = selectMode(edid_ ? &*edid_ : nullptr, config_.mode);
    if (!choice)
        return fail(choice.error().context("hdmi: "));
    if (choice->timing.interlaced)
        return fail(Errc::refused, "hdmi: " + choice->timing.describe() +
                                       " is interlaced; the timing controller is progressive only");
    drivers::Adv7511Video video;
    video.hdmi = edid_ && edid_->isHdmi(); // DVI for DVI/DP-adapter monitors and the fallback
    video.aspect16x9 = choice->timing.width() * 9 == choice->timing.height() * 16;
    video.hsyncPositive = choice->timing.hsyncPositive;
    video.vsyncPositive = choice->timing.vsyncPositive;
    if (auto s = tx.configureVideo(video); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = allocate(choice->timing); !s)
        return s;
    if (auto s = hw_.scanout->stop(); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = hw_.vtc->program(toVtcTiming(choice->timing)); !s)
        return fail(s.error().context("hdmi: "));
    drivers::ScanoutConfig config;
    config.framebuffers = {buffers_[0]->busAddress(), buffers_[1]->busAddress()};
    config.stride = stride_;
    config.width = static_cast<std::uint32_t>(choice->timing.width());
    config.format = drivers::ScanoutFormat::xrgb8888;
    if (auto s = hw_.scanout->configure(config); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = hw_.scanout->start(); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = hw_.vtc->start(); !s)
        return fail(s.error().context("hdmi: "));
    back_ = 1;
    running_ = true;
    note("mode " + choice->timing.describe() + ": " + choice->reason);
    mode_ = std::move(*choice);
    return ok();
}

Status HdmiOutput::shutDown()
{
    running_ = false;
    if (auto s = hw_.scanout->stop(); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = hw_.vtc->stop(); !s)
        return fail(s.error().context("hdmi: "));
    return ok();
}

Status HdmiOutput::poll()
{
    auto event = hw_.transmitter->takeHotPlugEvent();
    if (!event)
        return fail(event.error().context("hdmi: "));
    if (running_) {
        auto st = hw_.scanout->status();
        if (st)
            underruns_ += st->underruns;
    }
    if (!*event)
        return ok();
    ++hotPlugs_;
    auto sense = hw_.transmitter->sense();
    if (!sense)
        return fail(sense.error().context("hdmi: "));
    if (!sense->hotPlug) {
        note("monitor unplugged; scan-out stopped");
        return shutDown();
    }
    note("monitor plugged in; reading its EDID");
    return bringUp();
}

Status HdmiOutput::present(const image::Image8& panorama, const lut::PanoramaGrid& grid)
{
    return show([&](Framebuffer& fb) { return compose(panorama, grid, config_.fit, config_.views, fb); });
}

Status HdmiOutput::presentViews(const image::Image8& panorama, std::span<const image::Image8* const> views)
{
    return show([&](Framebuffer& fb) {
        composeStitchedViews(panorama, views, fb);
        return ok();
    });
}

// Draws into the back framebuffer and flips to it at the next vertical blank.
Status HdmiOutput::show(const std::function<Status(Framebuffer&)>& draw)
{
    if (!running_)
        return ok();
    auto& buffer = *buffers_[back_];
    Framebuffer fb{buffer.bytes(), mode_->timing.width(), mode_->timing.height(), stride_};
    if (auto s = draw(fb); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = buffer.syncForDevice(0, buffer.size()); !s)
        return fail(s.error().context("hdmi: "));
    if (auto s = hw_.scanout->show(back_); !s)
        return fail(s.error().context("hdmi: "));
    back_ ^= 1u;
    return ok();
}

Status HdmiOutput::stop()
{
    if (!running_)
        return ok();
    auto s = shutDown();
    if (s)
        s = hw_.transmitter->powerDown();
    return s;
}

} // namespace camhead::output
