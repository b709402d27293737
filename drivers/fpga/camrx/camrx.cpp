// Camera receiver driver on the generated camrx register map.
#include "camhead/drivers/camrx.hpp"

#include "camhead/regs/panohead/camrx.hpp"

namespace camhead::drivers {

namespace camrx = regs::panohead::camrx;

std::uint32_t CamrxDriver::minimumStride(int width, bool bayer)
{
    const std::uint32_t bytes = std::uint32_t(width) * bytesPerPixel(bayer);
    return (bytes + 63) / 64 * 64;
}

Status CamrxDriver::configure(const CamrxConfig& config)
{
    const std::string who = window_.name() + ": ";
    if (config.width <= 0 || config.height <= 0 || config.width > 0xffff || config.height > 0xffff)
        return fail(Errc::invalid_argument, who + "geometry " + std::to_string(config.width) + "x" +
                                                std::to_string(config.height) + " is invalid");
    const std::uint32_t stride =
        config.stride ? config.stride : minimumStride(config.width, config.bayer);
    if (stride % 64 || stride < std::uint32_t(config.width) * bytesPerPixel(config.bayer))
        return fail(Errc::invalid_argument,
                    who + "stride " + std::to_string(stride) + " is not a multiple of 64 holding a line");
    const std::size_t slotBytes = std::size_t(stride) * std::size_t(config.height);
    for (std::size_t i = 0; i < 3; ++i) {
        const auto* slot = config.ring[i];
        if (!slot || slot->size() < slotBytes || slot->busAddress() % 64 ||
            slot->busAddress() + slotBytes > 0x1'0000'0000ull)
            return fail(Errc::invalid_argument,
                        who + "ring slot " + std::to_string(i) + " must be a 64-byte aligned buffer of " +
                            std::to_string(slotBytes) + " bytes below 4 GiB");
        slots_[i] = slot->busAddress();
    }
    if (config.clipLow >= config.clipHigh || config.clipHigh > 1023)
        return fail(Errc::invalid_argument, who + "clip thresholds: LOW " + std::to_string(config.clipLow) +
                                                " must be below HIGH " + std::to_string(config.clipHigh) +
                                                ", at most 1023 (10-bit codes)");
    if (auto s = enable(false); !s)
        return s;
    struct Write {
        std::uint32_t offset, value;
    };
    const std::uint32_t format = config.bayer ? camrx::PIXEL_FORMAT::FORMAT::RAW10
                                              : camrx::PIXEL_FORMAT::FORMAT::MONO10;
    const Write writes[] = {
        {camrx::GEOMETRY::offset, camrx::GEOMETRY::WIDTH::make(std::uint32_t(config.width)) |
                                      camrx::GEOMETRY::HEIGHT::make(std::uint32_t(config.height))},
        {camrx::PIXEL_FORMAT::offset, camrx::PIXEL_FORMAT::FORMAT::make(format) |
                                          camrx::PIXEL_FORMAT::BAYER_ORDER::make(camrx::PIXEL_FORMAT::BAYER_ORDER::RGGB)},
        {camrx::RING_ADDR::offset(0), std::uint32_t(slots_[0])},
        {camrx::RING_ADDR::offset(1), std::uint32_t(slots_[1])},
        {camrx::RING_ADDR::offset(2), std::uint32_t(slots_[2])},
        {camrx::RING_STRIDE::offset, stride},
        {camrx::STAT_CLIP_THRESH::offset, camrx::STAT_CLIP_THRESH::LOW::make(config.clipLow) |
                                              camrx::STAT_CLIP_THRESH::HIGH::make(config.clipHigh)},
        {camrx::ERR_FLAGS::offset, 0xffffffffu},
    };
    for (const auto& w : writes)
        if (auto s = window_.write32(w.offset, w.value); !s)
            return s;
    stride_ = stride;
    return ok();
}

Status CamrxDriver::enable(bool on)
{
    return window_.write32(camrx::CTRL::offset, camrx::CTRL::ENABLE::make(on ? 1 : 0) |
                                                    camrx::CTRL::STATS_ENABLE::make(1));
}

Result<std::uint32_t> CamrxDriver::frameCount() { return window_.read32(camrx::FRAME_COUNT::offset); }

Result<std::uint64_t> CamrxDriver::lastFrameAddress()
{
    auto index = window_.read32(camrx::RING_INDEX::offset);
    if (!index)
        return fail(index.error());
    if (!camrx::RING_INDEX::VALID::get(*index))
        return fail(Errc::not_found, window_.name() + ": no frame received yet");
    const auto slot = camrx::RING_INDEX::LAST::get(*index);
    if (slot > 2)
        return fail(Errc::mismatch, window_.name() + ": RING_INDEX.LAST " + std::to_string(slot) + " is not a slot");
    return slots_[slot];
}

Result<CamrxStats> CamrxDriver::readStatistics()
{
    CamrxStats stats;
    auto before = window_.read32(camrx::STAT_FRAME::offset);
    if (!before)
        return fail(before.error());
    auto read = [&](std::uint32_t offset, std::uint32_t& out) -> Status {
        auto v = window_.read32(offset);
        if (!v)
            return fail(v.error());
        out = *v;
        return ok();
    };
    std::uint32_t mean = 0;
    if (auto s = read(camrx::STAT_MEAN::offset, mean); !s)
        return fail(s.error());
    if (auto s = read(camrx::STAT_CLIP_HIGH::offset, stats.clipHigh); !s)
        return fail(s.error());
    if (auto s = read(camrx::STAT_CLIP_LOW::offset, stats.clipLow); !s)
        return fail(s.error());
    for (std::uint32_t i = 0; i < camrx::HIST::count; ++i)
        if (auto s = read(camrx::HIST::offset(i), stats.histogram[i]); !s)
            return fail(s.error());
    auto after = window_.read32(camrx::STAT_FRAME::offset);
    if (!after)
        return fail(after.error());
    if (*after != *before)
        return fail(Errc::mismatch, window_.name() + ": statistics changed while reading (frame " +
                                        std::to_string(*before) + " -> " + std::to_string(*after) + ")");
    stats.frame = *before;
    stats.mean = camrx::STAT_MEAN::MEAN::get(mean) / 16.0;
    return stats;
}

Result<std::uint32_t> CamrxDriver::takeErrors()
{
    auto flags = window_.read32(camrx::ERR_FLAGS::offset);
    if (!flags)
        return flags;
    if (*flags)
        if (auto s = window_.write32(camrx::ERR_FLAGS::offset, *flags); !s)
            return fail(s.error());
    return flags;
}

} // namespace camhead::drivers
