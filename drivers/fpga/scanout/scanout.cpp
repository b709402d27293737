// Framebuffer scan-out: configuration checks, enable, flips, status with underrun count.
#include "camhead/drivers/scanout.hpp"

#include "camhead/regs/panohead/scanout.hpp"

namespace camhead::drivers {

namespace so = regs::panohead::scanout;

unsigned bytesPerPixel(ScanoutFormat format)
{
    switch (format) {
    case ScanoutFormat::rgb888: return 3;
    case ScanoutFormat::xrgb8888: return 4;
    case ScanoutFormat::yuyv: return 2;
    case ScanoutFormat::mono8: return 1;
    }
    return 0;
}

Status ScanoutDriver::configure(const ScanoutConfig& config)
{
    const std::string& name = window_.name();
    for (std::size_t i = 0; i < config.framebuffers.size(); ++i) {
        const auto address = config.framebuffers[i];
        if (address % 64 != 0 || address > 0xffff'ffffu)
            return fail(Errc::invalid_argument,
                        name + ": framebuffer " + std::to_string(i) + " at " + hex(address) +
                            " must be 64-byte aligned and below 4 GiB (FB_ADDR)");
    }
    if (config.stride % 64 != 0 || config.stride < config.width * bytesPerPixel(config.format))
        return fail(Errc::invalid_argument,
                    name + ": stride " + std::to_string(config.stride) +
                        " must be a multiple of 64 holding " + std::to_string(config.width) +
                        " pixels of " + std::to_string(bytesPerPixel(config.format)) +
                        " bytes (STRIDE)");
    if (auto s = stop(); !s)
        return s;
    Status status = ok();
    for (std::uint32_t i = 0; i < 2 && status; ++i)
        status = window_.write32(so::FB_ADDR::offset(i),
                                 static_cast<std::uint32_t>(config.framebuffers[i]));
    if (status)
        status = window_.write32(so::STRIDE::offset, config.stride);
    if (status)
        status = window_.write32(so::FORMAT::offset,
                                 so::FORMAT::PIXEL::make(static_cast<std::uint32_t>(config.format)));
    if (status)
        status = window_.write32(so::FB_INDEX::offset, 0);
    if (!status)
        return fail(status.error().context(name + " configure: "));
    flipOnVsync_ = config.flipOnVsync;
    return ok();
}

Status ScanoutDriver::start()
{
    return window_.write32(so::CTRL::offset, so::CTRL::ENABLE::make(1) |
                                                 so::CTRL::FLIP_ON_VSYNC::make(flipOnVsync_ ? 1 : 0));
}

Status ScanoutDriver::stop() { return window_.update32(so::CTRL::offset, so::CTRL::ENABLE::mask, 0); }

Status ScanoutDriver::show(unsigned index)
{
    if (index > 1)
        return fail(Errc::invalid_argument,
                    window_.name() + ": framebuffer " + std::to_string(index) + " (FB_INDEX 0..1)");
    return window_.write32(so::FB_INDEX::offset, so::FB_INDEX::INDEX::make(index));
}

Result<ScanoutStatus> ScanoutDriver::status()
{
    auto st = window_.read32(so::STATUS::offset);
    auto underruns = window_.read32(so::UNDERRUN_COUNT::offset);
    auto frames = window_.read32(so::FRAME_COUNT::offset);
    if (!st || !underruns || !frames)
        return fail(Error(Errc::io, window_.name() + ": status registers unreadable"));
    return ScanoutStatus{so::STATUS::ACTIVE::get(*st) != 0, so::STATUS::SHOWN::get(*st),
                         so::STATUS::FLIP_PENDING::get(*st) != 0, *underruns, *frames};
}

} // namespace camhead::drivers
