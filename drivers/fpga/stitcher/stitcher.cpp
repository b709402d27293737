// Stitcher driver on the generated stitcher register map and the LUT file contract.
#include "camhead/drivers/stitcher.hpp"

#include "camhead/regs/lut_format.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace camhead::drivers {

namespace st = regs::panohead::stitcher;
namespace hdr = lutfmt::header;

namespace {

std::uint32_t fixed16(double value)
{
    return static_cast<std::uint32_t>(std::clamp<long long>(std::llround(value * 65536.0), 0, 0xffffffffll));
}

} // namespace

Result<StitcherDriver::LoadedLut> StitcherDriver::upload(std::span<const std::uint8_t> lutFile, unsigned maxK)
{
    // The fields the IP needs (lut-format.md, generated from lut-header.json).
    if (lutFile.size() < lutfmt::FIXED_HEADER_BYTES || hdr::MAGIC::read(lutFile) != lutfmt::MAGIC)
        return fail(Errc::parse, "stitcher: not a camhead LUT (" + std::to_string(lutFile.size()) + " bytes)");
    const auto headerBytes = static_cast<std::size_t>(hdr::HEADER_BYTES::read(lutFile));
    LoadedLut lut;
    lut.width = int(hdr::WIDTH::read(lutFile));
    lut.height = int(hdr::HEIGHT::read(lutFile));
    lut.k = std::uint32_t(hdr::K::read(lutFile));
    lut.cameras = unsigned(hdr::CAMERA_COUNT::read(lutFile));
    const auto entryBytes = static_cast<std::size_t>(hdr::ENTRY_BYTES::read(lutFile));
    lut.crc = hdr::ENTRIES_CRC::read(lutFile);
    lut.blend = unsigned(hdr::BLEND::read(lutFile));
    if (headerBytes + entryBytes != lutFile.size())
        return fail(Errc::parse, "stitcher: LUT header says " + std::to_string(headerBytes + entryBytes) +
                                     " bytes, the file has " + std::to_string(lutFile.size()));
    if (lut.k < 1 || lut.k > maxK)
        return fail(Errc::refused, "stitcher: LUT has K=" + std::to_string(lut.k) +
                                       ", the design takes at most " + std::to_string(maxK));
    if (lut.cameras > 8)
        return fail(Errc::refused, "stitcher: LUT names " + std::to_string(lut.cameras) +
                                       " cameras, the IP has 8 source ports");
    // CTRL.BLEND must match the mode the LUT was built for (lut-header.json): it is what turns
    // the adaptive Gaussian range term on for a GAUSSIAN LUT with sigma_r.
    if (lut.blend > st::CTRL::BLEND::GAUSSIAN)
        return fail(Errc::parse, "stitcher: LUT blend mode " + std::to_string(lut.blend) +
                                     " is not nearest (0), feather (1) or gaussian (2)");
    auto buffer = dma_.allocate(lutFile.size(), "lut");
    if (!buffer)
        return fail(buffer.error());
    std::memcpy((*buffer)->cpu(), lutFile.data(), lutFile.size());
    if (auto s = (*buffer)->syncForDevice(0, lutFile.size()); !s)
        return fail(s.error());
    lut.buffer = std::move(*buffer);
    lut.size = std::uint32_t(lutFile.size());
    return lut;
}

// LUT_* and OUT_WIDTH/OUT_HEIGHT of one LUT.
Status StitcherDriver::programLut(const LoadedLut& lut)
{
    const std::uint64_t bus = lut.buffer->busAddress();
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::LUT_ADDR_LO::offset, std::uint32_t(bus)},
        {st::LUT_ADDR_HI::offset, std::uint32_t(bus >> 32)},
        {st::LUT_SIZE::offset, lut.size},
        {st::LUT_CRC_EXPECTED::offset, lut.crc},
        {st::LUT_K::offset, st::LUT_K::K::make(lut.k)},
        {st::OUT_WIDTH::offset, std::uint32_t(lut.width)},
        {st::OUT_HEIGHT::offset, std::uint32_t(lut.height)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = window_.write32(offset, value); !s)
            return s;
    return ok();
}

// Every register of one LUT job: what the IP reads at START to run it.
Status StitcherDriver::program(const LoadedLut& lut, const std::array<std::uint64_t, 2>& out, std::uint32_t stride,
                               unsigned next, bool autoFlip)
{
    if (auto s = programLut(lut); !s)
        return s;
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::OUT_ADDR::offset(0), std::uint32_t(out[0])},
        {st::OUT_ADDR::offset(1), std::uint32_t(out[1])},
        {st::OUT_STRIDE::offset, stride},
        {st::OUT_INDEX::offset, st::OUT_INDEX::NEXT::make(next) | st::OUT_INDEX::AUTO_FLIP::make(autoFlip ? 1 : 0)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = window_.write32(offset, value); !s)
            return s;
    return ok();
}

Status StitcherDriver::loadLut(std::span<const std::uint8_t> lutFile, unsigned maxK)
{
    auto lut = upload(lutFile, maxK);
    if (!lut)
        return fail(lut.error());
    if (auto s = programLut(*lut); !s)
        return s;
    width_ = lut->width;
    height_ = lut->height;
    cameras_ = lut->cameras;
    blend_ = lut->blend;
    panorama_ = std::move(*lut);
    // The output registers still hold the last job's: stitch() programs the panorama's again.
    registersHoldPanorama_ = views_.empty();
    return ok();
}

Status StitcherDriver::configureSources(const StitcherSources& sources)
{
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::CAM_SIZE::offset, st::CAM_SIZE::WIDTH::make(std::uint32_t(sources.width)) |
                                   st::CAM_SIZE::HEIGHT::make(std::uint32_t(sources.height))},
        {st::CAM_STRIDE::offset, sources.stride},
        {st::SOURCE_LEVELS::offset, st::SOURCE_LEVELS::BLACK::make(sources.black) |
                                        st::SOURCE_LEVELS::BITS::make(sources.bits)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = window_.write32(offset, value); !s)
            return s;
    return ok();
}

Status StitcherDriver::configureOutput(const StitcherOutput& output)
{
    if (width_ == 0)
        return fail(Errc::invalid_argument, "stitcher: load a LUT before configuring the output");
    if (output.multibandLevels > 6)
        return fail(Errc::invalid_argument, "stitcher: " + std::to_string(output.multibandLevels) +
                                                " multi-band levels, MB_CTRL.LEVELS takes 1..6 (0: off)");
    if (output.multibandLevels > 0 && hdr_)
        return fail(Errc::invalid_argument, "stitcher: multi-band blending does not combine with the HDR merge");
    const std::uint32_t stride = output.stride ? output.stride : framebufferStride(width_);
    const std::size_t bytes = std::size_t(stride) * std::size_t(height_);
    for (std::size_t i = 0; i < 2; ++i) {
        const auto* fb = output.framebuffers[i];
        if (!fb || fb->size() < bytes || fb->busAddress() % 64)
            return fail(Errc::invalid_argument, "stitcher: framebuffer " + std::to_string(i) +
                                                    " must be a 64-byte aligned buffer of " +
                                                    std::to_string(bytes) + " bytes");
    }
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::OUT_ADDR::offset(0), std::uint32_t(output.framebuffers[0]->busAddress())},
        {st::OUT_ADDR::offset(1), std::uint32_t(output.framebuffers[1]->busAddress())},
        {st::OUT_STRIDE::offset, stride},
        {st::OUT_INDEX::offset, st::OUT_INDEX::AUTO_FLIP::make(1)},
        {st::OUT_FORMAT::offset, st::OUT_FORMAT::PIXEL::make(st::OUT_FORMAT::PIXEL::RGB888)},
        {st::TONEMAP_CTRL::offset, st::TONEMAP_CTRL::OPERATOR::make(static_cast<std::uint32_t>(output.tonemap)) |
                                       st::TONEMAP_CTRL::GAMMA_ENABLE::make(output.gamma ? 1 : 0)},
        {st::TONEMAP_SCALE::offset, fixed16(output.tonemapScale)},
        {st::TONEMAP_WHITE::offset, fixed16(output.tonemapWhite)},
        {st::MB_CTRL::offset, st::MB_CTRL::ENABLE::make(output.multibandLevels > 0 ? 1 : 0) |
                                  st::MB_CTRL::LEVELS::make(output.multibandLevels > 0 ? output.multibandLevels : 4)},
        {st::IRQ_ENABLE::offset, st::IRQ_ENABLE::DONE::make(1) | st::IRQ_ENABLE::ERROR::make(1)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = window_.write32(offset, value); !s)
            return s;
    outStride_ = stride;
    multibandLevels_ = output.multibandLevels;
    outAddr_ = {output.framebuffers[0]->busAddress(), output.framebuffers[1]->busAddress()};
    next_ = 0;
    registersHoldPanorama_ = views_.empty();
    return ok();
}

double StitcherFrameStats::dynamicRangeStops() const
{
    return radianceMin > 0 && radianceMax > radianceMin ? std::log2(radianceMax / radianceMin) : 0;
}

Status StitcherDriver::configureHdr(const StitcherHdr& hdr)
{
    if (!hdr.inverseResponse.empty() && hdr.inverseResponse.size() != 4096)
        return fail(Errc::invalid_argument, "stitcher: inverse response table has " +
                                                std::to_string(hdr.inverseResponse.size()) +
                                                " entries, RESPONSE_DATA takes 4096");
    if (hdr.enable && multibandLevels_ > 0)
        return fail(Errc::invalid_argument, "stitcher: the HDR merge does not combine with multi-band blending");
    if (hdr.clipLow >= hdr.clipHigh || hdr.clipHigh > 4095)
        return fail(Errc::invalid_argument, "stitcher: HDR_CLIP LOW " + std::to_string(hdr.clipLow) +
                                                " must be below HIGH " + std::to_string(hdr.clipHigh) +
                                                " (12-bit codes)");
    if (!hdr.inverseResponse.empty()) {
        if (auto s = window_.write32(st::RESPONSE_INDEX::offset, 0); !s)
            return s;
        for (auto entry : hdr.inverseResponse)
            if (auto s = window_.write32(st::RESPONSE_DATA::offset, entry); !s)
                return s;
    }
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {st::HDR_CTRL::offset, st::HDR_CTRL::RESPONSE_ENABLE::make(hdr.inverseResponse.empty() ? 0 : 1) |
                                   st::HDR_CTRL::WEIGHT::make(static_cast<std::uint32_t>(hdr.weight))},
        {st::HDR_CLIP::offset, st::HDR_CLIP::LOW::make(hdr.clipLow) | st::HDR_CLIP::HIGH::make(hdr.clipHigh)},
    };
    for (const auto& [offset, value] : writes)
        if (auto s = window_.write32(offset, value); !s)
            return s;
    hdr_ = hdr.enable;
    return ok();
}

Status StitcherDriver::setInverseExposures(std::span<const double> inverseExposure)
{
    if (inverseExposure.size() > 8)
        return fail(Errc::invalid_argument, "stitcher: " + std::to_string(inverseExposure.size()) +
                                                " inverse exposures, HDR_INV_EXPOSURE has 8");
    for (std::size_t c = 0; c < inverseExposure.size(); ++c) {
        const double v = inverseExposure[c];
        if (!(v > 0) || v >= 65536)
            return fail(Errc::invalid_argument, "stitcher: HDR_INV_EXPOSURE" + std::to_string(c) +
                                                    " = " + std::to_string(v) +
                                                    " is outside u16.16 (0, 65536)");
        if (auto s = window_.write32(st::HDR_INV_EXPOSURE::offset(std::uint32_t(c)), std::max<std::uint32_t>(fixed16(v), 1)); !s)
            return s;
    }
    return ok();
}

Result<StitcherFrameStats> StitcherDriver::frameStats()
{
    if (panoramaStats_)
        return *panoramaStats_; // the registers hold the last view's
    StitcherFrameStats stats;
    std::uint32_t* fields[] = {&stats.covered, &stats.clipHigh, &stats.clipLow};
    const std::uint32_t offsets[] = {st::HDR_STAT_COVERED::offset, st::HDR_STAT_CLIP_HIGH::offset,
                                     st::HDR_STAT_CLIP_LOW::offset};
    for (std::size_t i = 0; i < 3; ++i) {
        auto v = window_.read32(offsets[i]);
        if (!v)
            return fail(v.error());
        *fields[i] = *v;
    }
    auto lo = window_.read32(st::HDR_STAT_RAD_MIN::offset);
    if (!lo)
        return fail(lo.error());
    auto hi = window_.read32(st::HDR_STAT_RAD_MAX::offset);
    if (!hi)
        return fail(hi.error());
    stats.radianceMin = *lo / 16777216.0;
    stats.radianceMax = *hi / 65536.0;
    return stats;
}

Status StitcherDriver::run(unsigned blend, hal::Nanos timeout, const std::string& job)
{
    if (auto s = window_.write32(st::IRQ_STATUS::offset, 0xffffffffu); !s)
        return s;
    if (irq_)
        if (auto s = irq_->enable(); !s)
            return s;
    const std::uint32_t ctrl = st::CTRL::START::make(1) | st::CTRL::BILINEAR::make(1) |
                               st::CTRL::BLEND::make(blend) | st::CTRL::TONEMAP_ENABLE::make(1) |
                               st::CTRL::HDR_ENABLE::make(hdr_ ? 1 : 0);
    if (auto s = window_.write32(st::CTRL::offset, ctrl); !s)
        return s;
    if (irq_)
        if (auto waited = irq_->wait(timeout); !waited)
            return fail(Error(waited.error()).context("stitcher: " + job + " did not complete"));
    auto status = window_.read32(st::STATUS::offset);
    if (!status)
        return fail(status.error());
    if (st::STATUS::ERROR::get(*status)) {
        auto code = window_.read32(st::ERR_CODE::offset);
        const auto value = code ? st::ERR_CODE::CODE::get(*code) : 0xffu;
        std::string name = "code " + std::to_string(value);
        if (const auto* design = regs::findDesign("panohead"))
            if (const auto* ip = design->findIpCore("stitcher"))
                if (const auto* reg = ip->findRegister("ERR_CODE"))
                    if (const auto* field = reg->findField("CODE"))
                        if (const auto* e = field->findEnum(value))
                            name = std::string(e->name);
        return fail(value == st::ERR_CODE::CODE::LUT_CRC ? Errc::mismatch : Errc::io,
                    "stitcher: " + job + " stopped with ERR_CODE " + name);
    }
    if (!st::STATUS::DONE::get(*status))
        return fail(Errc::timeout, "stitcher: " + job + ": STATUS " + hex(*status, 8) + " without DONE");
    auto counted = perf();
    if (!counted)
        return fail(counted.error());
    lastJobs_.back().perf = *counted;
    return ok();
}

Status StitcherDriver::stitch(std::span<const std::uint64_t> sources, hal::Nanos timeout)
{
    if (sources.size() < cameras_)
        return fail(Errc::invalid_argument, "stitcher: " + std::to_string(sources.size()) +
                                                " source frames for a LUT of " +
                                                std::to_string(cameras_) + " cameras");
    for (std::size_t c = 0; c < sources.size() && c < 8; ++c)
        if (auto s = window_.write32(st::CAM_BASE::offset(std::uint32_t(c)), std::uint32_t(sources[c])); !s)
            return s;
    lastJobs_.assign(1, StitcherJobPerf{width_, height_, {}});
    panoramaStats_.reset();
    if (!registersHoldPanorama_ || !views_.empty()) {
        // The registers may hold the last view's job: the panorama's, with NEXT set by the
        // driver (AUTO_FLIP flips after every job, so it is off while views run).
        if (!panorama_.buffer || outAddr_[0] == 0)
            return fail(Errc::invalid_argument, "stitcher: load a LUT and configure the output before stitching");
        if (auto s = program(panorama_, outAddr_, outStride_, next_, views_.empty()); !s)
            return s;
        registersHoldPanorama_ = true;
    }
    auto index = window_.read32(st::OUT_INDEX::offset);
    if (!index)
        return fail(index.error());
    const unsigned target = st::OUT_INDEX::NEXT::get(*index);
    if (auto s = run(blend_, timeout, "frame"); !s)
        return s;
    lastFramebuffer_ = target;
    next_ = target ^ 1u;
    if (views_.empty())
        return ok();
    auto stats = frameStats();
    if (!stats)
        return fail(stats.error());
    panoramaStats_ = *stats;
    registersHoldPanorama_ = false;
    for (std::size_t v = 0; v < views_.size(); ++v) {
        View& view = views_[v];
        lastJobs_.push_back({view.width, view.height, {}});
        if (auto s = program(view.lut, view.out, view.stride, view.next, false); !s)
            return s;
        if (auto s = run(view.lut.blend, timeout, "view " + std::to_string(v)); !s)
            return s;
        view.last = view.next;
        view.next ^= 1u;
    }
    return ok();
}

Result<std::size_t> StitcherDriver::addView(std::span<const std::uint8_t> lutFile, unsigned maxK,
                                            const StitcherViewOutput& output)
{
    if (width_ == 0 || outAddr_[0] == 0)
        return fail(Errc::invalid_argument, "stitcher: load the panorama's LUT and configure its output before a view");
    auto lut = upload(lutFile, maxK);
    if (!lut)
        return fail(lut.error());
    if (lut->cameras != cameras_)
        return fail(Errc::mismatch, "stitcher: a view's LUT names " + std::to_string(lut->cameras) +
                                        " cameras, the panorama's " + std::to_string(cameras_));
    View view;
    view.width = lut->width;
    view.height = lut->height;
    view.stride = output.stride ? output.stride : framebufferStride(view.width);
    const std::size_t bytes = std::size_t(view.stride) * std::size_t(view.height);
    for (std::size_t i = 0; i < 2; ++i) {
        const auto* fb = output.framebuffers[i];
        if (!fb || fb->size() < bytes || fb->busAddress() % 64 || view.stride % 64)
            return fail(Errc::invalid_argument, "stitcher: view framebuffer " + std::to_string(i) +
                                                    " must be a 64-byte aligned buffer of " +
                                                    std::to_string(bytes) + " bytes");
        view.out[i] = fb->busAddress();
    }
    view.lut = std::move(*lut);
    views_.push_back(std::move(view));
    return views_.size() - 1;
}

Status StitcherDriver::replaceViewLut(std::size_t view, std::span<const std::uint8_t> lutFile, unsigned maxK)
{
    if (view >= views_.size())
        return fail(Errc::not_found, "stitcher: no view " + std::to_string(view));
    auto lut = upload(lutFile, maxK);
    if (!lut)
        return fail(lut.error());
    View& v = views_[view];
    if (lut->width != v.width || lut->height != v.height || lut->cameras != cameras_)
        return fail(Errc::mismatch, "stitcher: view " + std::to_string(view) + " is " + std::to_string(v.width) + "x" +
                                        std::to_string(v.height) + " of " + std::to_string(cameras_) +
                                        " cameras, the new LUT " + std::to_string(lut->width) + "x" +
                                        std::to_string(lut->height) + " of " + std::to_string(lut->cameras));
    v.lut = std::move(*lut);
    return ok();
}

void StitcherDriver::clearViews()
{
    views_.clear();
    registersHoldPanorama_ = false;
}

Result<StitcherPerf> StitcherDriver::perf()
{
    return readPerfCounters(window_, {st::PERF_CYCLES::offset, st::PERF_DDR_RD_BYTES::offset,
                                      st::PERF_DDR_WR_BYTES::offset, st::PERF_FRAMES::offset});
}

} // namespace camhead::drivers
