// Camera receiver model: demosaic, ring writes, per-frame statistics.
#include "camhead/hal/emu/camrx_model.hpp"

#include "camhead/regs/panohead/camrx.hpp"

#include <algorithm>
#include <array>

namespace camhead::hal::emu {

namespace camrx = regs::panohead::camrx;

CamrxModel::CamrxModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory)
    : RegisterFileModel(std::move(instance), ip), memory_(memory)
{
}

Status CamrxModel::onWrite(const regs::Register& reg, std::uint32_t, std::uint32_t after)
{
    if (reg.offset == camrx::CTRL::offset && camrx::CTRL::SOFT_RESET::get(after)) {
        reset();
        slot_ = 0;
        return ok();
    }
    if (reg.offset == camrx::CTRL::offset) {
        const std::uint32_t status = camrx::STATUS::RUNNING::make(camrx::CTRL::ENABLE::get(after));
        return hwSet("STATUS", status);
    }
    return ok();
}

unsigned CamrxModel::outputBytesPerPixel() const
{
    const auto format = camrx::PIXEL_FORMAT::FORMAT::get(*peek("PIXEL_FORMAT"));
    switch (format) {
    case camrx::PIXEL_FORMAT::FORMAT::RAW8:
    case camrx::PIXEL_FORMAT::FORMAT::RAW10:
    case camrx::PIXEL_FORMAT::FORMAT::RAW12: return 6;
    case camrx::PIXEL_FORMAT::FORMAT::MONO8:
    case camrx::PIXEL_FORMAT::FORMAT::MONO10:
    case camrx::PIXEL_FORMAT::FORMAT::MONO12: return 2;
    default: return 0;
    }
}

void CamrxModel::flagError(std::uint32_t flagMask)
{
    (void)hwSet("ERR_FLAGS", *peek("ERR_FLAGS") | flagMask);
    (void)hwSetField("STATUS", "ERR_PENDING", 1);
}

Status CamrxModel::writeFrame(const RawFrame& frame, std::span<std::uint8_t> slot,
                              std::uint32_t stride)
{
    const int w = frame.width, h = frame.height;
    auto raw = [&](int x, int y) {
        x = std::clamp(x, 0, w - 1);
        y = std::clamp(y, 0, h - 1);
        return int(frame.pixels[std::size_t(y) * w + x]);
    };
    auto put16 = [&](std::size_t at, int value) {
        slot[at] = static_cast<std::uint8_t>(value);
        slot[at + 1] = static_cast<std::uint8_t>(value >> 8);
    };
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const std::size_t at = std::size_t(y) * stride + std::size_t(x) * (frame.bayer ? 6 : 2);
            if (!frame.bayer) {
                put16(at, raw(x, y));
                continue;
            }
            // RGGB: R at (even, even), B at (odd, odd), G elsewhere.
            const bool evenRow = (y & 1) == 0, evenCol = (x & 1) == 0;
            const int centre = raw(x, y);
            const int cross = (raw(x - 1, y) + raw(x + 1, y) + raw(x, y - 1) + raw(x, y + 1) + 2) / 4;
            const int diagonal =
                (raw(x - 1, y - 1) + raw(x + 1, y - 1) + raw(x - 1, y + 1) + raw(x + 1, y + 1) + 2) / 4;
            const int horizontal = (raw(x - 1, y) + raw(x + 1, y) + 1) / 2;
            const int vertical = (raw(x, y - 1) + raw(x, y + 1) + 1) / 2;
            std::array<int, 3> rgb{};
            if (evenRow && evenCol)
                rgb = {centre, cross, diagonal};
            else if (!evenRow && !evenCol)
                rgb = {diagonal, cross, centre};
            else if (evenRow) // green on a red row
                rgb = {horizontal, centre, vertical};
            else // green on a blue row
                rgb = {vertical, centre, horizontal};
            put16(at, rgb[0]);
            put16(at + 2, rgb[1]);
            put16(at + 4, rgb[2]);
        }
    }
    return ok();
}

void CamrxModel::updateStatistics(const RawFrame& frame, unsigned bits)
{
    const std::uint32_t thresholds = *peek("STAT_CLIP_THRESH");
    const std::uint32_t low = camrx::STAT_CLIP_THRESH::LOW::get(thresholds);
    const std::uint32_t high = camrx::STAT_CLIP_THRESH::HIGH::get(thresholds);
    std::array<std::uint32_t, 64> histogram{};
    std::uint64_t sum = 0;
    std::uint32_t clipLow = 0, clipHigh = 0;
    for (auto v : frame.pixels) {
        histogram[std::min<std::size_t>(v >> (bits - 6), 63)]++;
        sum += v;
        clipLow += v <= low ? 1u : 0u;
        clipHigh += v >= high ? 1u : 0u;
    }
    const std::uint64_t meanFixed = frame.pixels.empty() ? 0 : sum * 16 / frame.pixels.size();
    (void)hwSet("STAT_MEAN", static_cast<std::uint32_t>(std::min<std::uint64_t>(meanFixed, 0xffff)));
    (void)hwSet("STAT_CLIP_LOW", clipLow);
    (void)hwSet("STAT_CLIP_HIGH", clipHigh);
    for (std::size_t i = 0; i < histogram.size(); ++i)
        (void)hwSet("HIST" + std::to_string(i), histogram[i]);
}

Status CamrxModel::receive(const RawFrame& frame)
{
    const std::uint32_t ctrl = *peek("CTRL");
    if (!camrx::CTRL::ENABLE::get(ctrl)) {
        ++dropped_;
        return fail(Errc::refused, instanceName() + ": frame dropped, receiver disabled");
    }
    const std::uint32_t geometry = *peek("GEOMETRY");
    const int width = int(camrx::GEOMETRY::WIDTH::get(geometry));
    const int height = int(camrx::GEOMETRY::HEIGHT::get(geometry));
    const unsigned bpp = outputBytesPerPixel();
    const auto format = camrx::PIXEL_FORMAT::FORMAT::get(*peek("PIXEL_FORMAT"));
    const bool formatBayer = bpp == 6;
    if (width != frame.width || height != frame.height || bpp == 0 || formatBayer != frame.bayer) {
        flagError(camrx::ERR_FLAGS::SYNC_LOST::mask);
        ++dropped_;
        return fail(Errc::mismatch,
                    instanceName() + ": sensor sends " + std::to_string(frame.width) + "x" +
                        std::to_string(frame.height) + (frame.bayer ? " Bayer" : " mono") +
                        ", receiver expects " + std::to_string(width) + "x" +
                        std::to_string(height) + " format " + std::to_string(format));
    }
    const std::uint32_t stride = *peek("RING_STRIDE");
    const std::uint64_t address = *peek("RING_ADDR" + std::to_string(slot_));
    auto slot = memory_.map(address, std::size_t(stride) * height);
    if (stride < width * bpp || stride % 64 != 0 || address % 64 != 0 || !slot) {
        flagError(camrx::ERR_FLAGS::OVERFLOW::mask);
        ++dropped_;
        return fail(Errc::refused, instanceName() + ": ring slot " + std::to_string(slot_) +
                                       " at " + hex(address, 8) + " stride " +
                                       std::to_string(stride) + " cannot hold a " +
                                       std::to_string(width) + "x" + std::to_string(height) +
                                       " frame");
    }
    if (auto s = writeFrame(frame, *slot, stride); !s)
        return s;
    const unsigned bits = format == camrx::PIXEL_FORMAT::FORMAT::RAW8 ||
                                  format == camrx::PIXEL_FORMAT::FORMAT::MONO8
                              ? 8
                          : format == camrx::PIXEL_FORMAT::FORMAT::RAW12 ||
                                  format == camrx::PIXEL_FORMAT::FORMAT::MONO12
                              ? 12
                              : 10;
    const std::uint32_t count = *peek("FRAME_COUNT") + 1;
    (void)hwSet("FRAME_COUNT", count);
    if (camrx::CTRL::STATS_ENABLE::get(ctrl)) {
        updateStatistics(frame, bits);
        (void)hwSet("STAT_FRAME", count);
    }
    (void)hwSet("RING_INDEX", camrx::RING_INDEX::LAST::make(slot_) | camrx::RING_INDEX::VALID::make(1));
    (void)hwSetField("STATUS", "SYNC_LOCKED", 1);
    slot_ = (slot_ + 1) % 3;
    return ok();
}

} // namespace camhead::hal::emu
