// One frame of the stitcher golden model from a LUT file and source frames, for the tests
// and measurements of tests/hal_emu (no Catch: errors come back as text).
#pragma once

#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace camhead::test {

// Source frames of one size, RGB48 interleaved, 12-bit codes.
struct SourceFrames {
    int width = 0, height = 0;
    std::vector<std::vector<std::uint16_t>> cameras; // width x height x 3 each
};

struct StitchRun {
    std::vector<std::uint8_t> pixels; // RGB888 rows packed
    std::string error;                // empty: the frame ran
};

// Runs one frame of `lut` (RGB888, 12-bit sources, black 0, no tone mapping) and returns
// the framebuffer's pixels, rows packed, or what failed.
inline StitchRun runStitcherModel(const std::vector<std::uint8_t>& lut, const SourceFrames& sources, std::uint32_t blend,
                                  bool bilinear, std::uint32_t extraCtrl = 0, std::uint32_t mbCtrl = 0)
{
    namespace st = regs::panohead::stitcher;
    using hal::emu::EmuMemory;
    using hal::emu::StitcherModel;
    constexpr std::uint64_t ddrBase = 0x1000'0000, lutAddr = ddrBase;
    StitchRun run;
    auto failed = [&](const std::string& what) {
        run.error = what;
        return run;
    };
    auto get = [&](std::size_t at, int size) {
        std::uint64_t v = 0;
        for (int i = 0; i < size; ++i)
            v |= std::uint64_t(lut[at + std::size_t(i)]) << (8 * i);
        return v;
    };
    const auto header = std::size_t(get(6, 2));
    const auto width = std::uint32_t(get(8, 4)), height = std::uint32_t(get(12, 4));
    const auto stride = std::uint32_t((std::size_t(sources.width) * 6 + 63) / 64 * 64);
    const std::size_t frameBytes = std::size_t(stride) * std::size_t(sources.height);
    const std::uint32_t outStride = (width * 3 + 63) / 64 * 64;
    const std::uint64_t camBase = (lutAddr + lut.size() + 63) / 64 * 64;
    const std::uint64_t outBase = camBase + (frameBytes + 63) / 64 * 64 * sources.cameras.size();
    EmuMemory memory{ddrBase, std::size_t(outBase - ddrBase) + std::size_t(outStride) * height};
    StitcherModel model{"stitcher", *regs::findDesign("panohead")->findIpCore("stitcher"), memory, 4, [] {}};
    auto at = memory.map(lutAddr, lut.size());
    if (!at)
        return failed("no memory for the LUT");
    std::copy(lut.begin(), lut.end(), at->begin());
    for (std::size_t c = 0; c < sources.cameras.size(); ++c) {
        const std::uint64_t base = camBase + (frameBytes + 63) / 64 * 64 * c;
        auto frame = memory.map(base, frameBytes);
        if (!frame)
            return failed("no memory for a source frame");
        for (int y = 0; y < sources.height; ++y)
            for (int x = 0; x < sources.width * 3; ++x) {
                const std::uint16_t code = sources.cameras[c][std::size_t(y) * std::size_t(sources.width) * 3 + std::size_t(x)];
                const std::size_t o = std::size_t(y) * stride + std::size_t(x) * 2;
                (*frame)[o] = std::uint8_t(code & 0xff);
                (*frame)[o + 1] = std::uint8_t(code >> 8);
            }
        if (!model.mmioWrite(st::CAM_BASE::offset(unsigned(c)), std::uint32_t(base)))
            return failed("CAM_BASE write refused");
    }
    // In this order; CTRL.START last.
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::LUT_ADDR_LO::offset, std::uint32_t(lutAddr)},
        {st::LUT_SIZE::offset, std::uint32_t(lut.size())},
        {st::LUT_CRC_EXPECTED::offset, crc32(std::span<const std::uint8_t>(lut).subspan(header))},
        {st::LUT_K::offset, std::uint32_t(get(16, 1))},
        {st::CAM_STRIDE::offset, stride},
        {st::CAM_SIZE::offset, st::CAM_SIZE::WIDTH::make(std::uint32_t(sources.width)) |
                                   st::CAM_SIZE::HEIGHT::make(std::uint32_t(sources.height))},
        {st::SOURCE_LEVELS::offset, st::SOURCE_LEVELS::BITS::make(12) | st::SOURCE_LEVELS::BLACK::make(0)},
        {st::OUT_WIDTH::offset, width},
        {st::OUT_HEIGHT::offset, height},
        {st::OUT_FORMAT::offset, st::OUT_FORMAT::PIXEL::make(st::OUT_FORMAT::PIXEL::RGB888)},
        {st::OUT_ADDR::offset(0), std::uint32_t(outBase)},
        {st::OUT_STRIDE::offset, outStride},
        {st::MB_CTRL::offset, mbCtrl},
        {st::CTRL::offset, st::CTRL::START::make(1) | st::CTRL::BLEND::make(blend) |
                               st::CTRL::BILINEAR::make(bilinear ? 1 : 0) | extraCtrl},
    };
    for (const auto& [offset, value] : writes)
        if (!model.mmioWrite(offset, value))
            return failed("register write at " + std::to_string(offset) + " refused");
    if (*model.peek("ERR_CODE") != st::ERR_CODE::CODE::NONE)
        return failed(model.lastError());
    std::vector<std::uint8_t>& pixels = run.pixels;
    for (std::uint32_t v = 0; v < height; ++v) {
        auto row = memory.map(outBase + std::uint64_t(v) * outStride, std::size_t(width) * 3);
        if (!row)
            return failed("framebuffer not mapped");
        pixels.insert(pixels.end(), row->begin(), row->end());
    }
    return run;
}

} // namespace camhead::test
