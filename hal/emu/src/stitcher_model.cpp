// Stitcher golden model: LUT header and CRC checks, bilinear fetch, blend, tone map, write.
#include "camhead/hal/emu/stitcher_model.hpp"

#include "camhead/base/crc32.hpp"
#include "camhead/kernels/multiband.hpp"
#include "camhead/regs/lut_format.hpp"
#include "camhead/regs/panohead/stitcher.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <functional>
#include <cmath>
#include <cstring>
#include <thread>

namespace camhead::hal::emu {

namespace st = regs::panohead::stitcher;
// The LUT file contract (lut-format.md), generated from fpga-bitstreams/panohead/lut-header.json.
namespace hdr = lutfmt::header;
namespace ent = lutfmt::entry;

namespace {

// Adaptive Gaussian range term (lut-format.md, "Adaptive Gaussian range term").
constexpr unsigned rangeRomEntries = 256; // d / sigma_r in 1/32 steps, 0 .. 255/32
constexpr int rangeRomFracBits = 5;
constexpr unsigned rangeMaxSlots = lutfmt::MAX_K; // the LUT format's K ceiling

// A little-endian 16-bit sample in one load (not two byte loads, shifted and or-ed).
[[gnu::always_inline]] inline std::uint16_t le16(const std::uint8_t* at)
{
    std::uint16_t v;
    std::memcpy(&v, at, sizeof v);
    if constexpr (std::endian::native == std::endian::big)
        v = static_cast<std::uint16_t>(v >> 8 | v << 8);
    return v;
}

} // namespace

StitcherModel::StitcherModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory,
                             unsigned maxK, std::function<void()> raiseIrq)
    : RegisterFileModel(std::move(instance), ip), memory_(memory), maxK_(maxK),
      raiseIrq_(std::move(raiseIrq)), gammaTable_(4096), response_(4096, 0u), log2Table_(1025),
      rangeTable_(rangeRomEntries)
{
    // exp(-x^2 / 2) at x = i / 32 as u1.14, the range term's ROM (entry 0 is exactly 1.0).
    for (std::size_t i = 0; i < rangeTable_.size(); ++i) {
        const double x = double(i) / double(1 << rangeRomFracBits);
        rangeTable_[i] = static_cast<std::uint16_t>(std::lround(16384.0 * std::exp(-x * x / 2)));
    }
    // log2(1 + i / 1024) as u0.16, the LOG operator's mantissa ROM.
    for (std::size_t i = 0; i < log2Table_.size(); ++i)
        log2Table_[i] = static_cast<std::uint32_t>(std::lround(std::log2(1.0 + double(i) / 1024.0) * 65536.0));
    // The sRGB curve as the IP's ROM holds it: 12-bit linear in, 8-bit code out.
    for (int i = 0; i < 4096; ++i) {
        const double t = i / 4095.0;
        const double e = t <= 0.0031308 ? 12.92 * t : 1.055 * std::pow(t, 1 / 2.4) - 0.055;
        gammaTable_[std::size_t(i)] = static_cast<std::uint8_t>(std::lround(e * 255.0));
    }
}

Status StitcherModel::onWrite(const regs::Register& reg, std::uint32_t, std::uint32_t after)
{
    if (reg.offset == st::RESPONSE_DATA::offset) {
        const std::uint32_t index = st::RESPONSE_INDEX::INDEX::get(*peek<st::RESPONSE_INDEX>());
        response_[index] = after;
        return hwSet<st::RESPONSE_INDEX>(st::RESPONSE_INDEX::INDEX::make((index + 1) & 0xfffu));
    }
    if (reg.offset != st::CTRL::offset)
        return ok();
    if (st::CTRL::SOFT_RESET::get(after)) {
        reset();
        std::fill(response_.begin(), response_.end(), 0u);
        return ok();
    }
    if (st::CTRL::START::get(after))
        runFrame();
    return ok();
}

bool StitcherModel::stop(std::uint32_t code, std::string why)
{
    lastError_ = instanceName() + ": " + std::move(why);
    (void)hwSet<st::ERR_CODE>(code);
    (void)hwSet<st::STATUS>(st::STATUS::ERROR::make(1) |
                              (*peek<st::STATUS>() & st::STATUS::LUT_VALID::mask));
    (void)hwSet<st::IRQ_STATUS>(*peek<st::IRQ_STATUS>() | st::IRQ_STATUS::ERROR::mask);
    if (st::IRQ_ENABLE::ERROR::get(*peek<st::IRQ_ENABLE>()) && raiseIrq_)
        raiseIrq_();
    return false;
}

void StitcherModel::runFrame()
{
    lastError_.clear();
    const std::uint64_t lutAddr = std::uint64_t(*peek<st::LUT_ADDR_HI>()) << 32 | *peek<st::LUT_ADDR_LO>();
    const std::uint32_t lutSize = *peek<st::LUT_SIZE>();
    auto lut = memory_.map(lutAddr, lutSize);
    if (!lut || lutSize < lutfmt::FIXED_HEADER_BYTES) {
        stop(st::ERR_CODE::CODE::DDR_READ, "LUT of " + std::to_string(lutSize) + " bytes at " +
                                               hex(lutAddr, 8) + " is not readable");
        return;
    }
    const std::span<const std::uint8_t> bytes = *lut;
    if (hdr::MAGIC::read(bytes) != lutfmt::MAGIC || hdr::VERSION::read(bytes) != lutfmt::VERSION) {
        stop(st::ERR_CODE::CODE::LUT_FORMAT, "no version-1 LUT header at " + hex(lutAddr, 8));
        return;
    }
    const auto headerBytes = static_cast<std::size_t>(hdr::HEADER_BYTES::read(bytes));
    const std::uint32_t width = hdr::WIDTH::read(bytes);
    const std::uint32_t height = hdr::HEIGHT::read(bytes);
    const unsigned k = unsigned(hdr::K::read(bytes));
    const unsigned cameras = unsigned(hdr::CAMERA_COUNT::read(bytes));
    const auto entryBytes = static_cast<std::size_t>(hdr::ENTRY_BYTES::read(bytes));
    if (headerBytes < lutfmt::FIXED_HEADER_BYTES || headerBytes + entryBytes != lutSize ||
        entryBytes != std::size_t(width) * height * k * lutfmt::ENTRY_BYTES) {
        stop(st::ERR_CODE::CODE::LUT_SIZE, "LUT_SIZE " + std::to_string(lutSize) +
                                               " does not match its header (" +
                                               std::to_string(headerBytes) + " + " +
                                               std::to_string(entryBytes) + " bytes)");
        return;
    }
    const auto entries = bytes.subspan(headerBytes, entryBytes);
    const bool unchanged = !entries.empty() && entries.size() == checkedEntries_.size() &&
                           std::memcmp(entries.data(), checkedEntries_.data(), entries.size()) == 0;
    if (!unchanged) {
        checkedEntries_.assign(entries.begin(), entries.end());
        checkedCrc_ = crc32(entries);
    }
    const std::uint32_t computed = checkedCrc_;
    (void)hwSet<st::LUT_CRC_COMPUTED>(computed);
    if (computed != *peek<st::LUT_CRC_EXPECTED>()) {
        (void)hwSet<st::STATUS>(0);
        stop(st::ERR_CODE::CODE::LUT_CRC, "LUT CRC " + hex(computed, 8) + " != expected " +
                                              hex(*peek<st::LUT_CRC_EXPECTED>(), 8));
        return;
    }
    (void)hwSet<st::STATUS>(st::STATUS::LUT_VALID::mask);
    const unsigned regK = st::LUT_K::K::get(*peek<st::LUT_K>());
    if (k != regK || k < 1 || k > maxK_) {
        stop(st::ERR_CODE::CODE::LUT_FORMAT, "LUT has K=" + std::to_string(k) + ", LUT_K is " +
                                                 std::to_string(regK) + " (design maximum " +
                                                 std::to_string(maxK_) + ")");
        return;
    }
    if (width != *peek<st::OUT_WIDTH>() || height != *peek<st::OUT_HEIGHT>()) {
        stop(st::ERR_CODE::CODE::BAD_GEOMETRY,
             "LUT is " + std::to_string(width) + "x" + std::to_string(height) +
                 ", OUT_WIDTH/OUT_HEIGHT are " + std::to_string(*peek<st::OUT_WIDTH>()) + "x" +
                 std::to_string(*peek<st::OUT_HEIGHT>()));
        return;
    }
    const auto format = st::OUT_FORMAT::PIXEL::get(*peek<st::OUT_FORMAT>());
    const unsigned outBpp = format == st::OUT_FORMAT::PIXEL::RGB888     ? 3
                            : format == st::OUT_FORMAT::PIXEL::XRGB8888 ? 4
                            : format == st::OUT_FORMAT::PIXEL::MONO8    ? 1
                                                                        : 0;
    if (outBpp == 0) {
        stop(st::ERR_CODE::CODE::BAD_GEOMETRY, "output format " + std::to_string(format) +
                                                   " is not modelled (RGB888, XRGB8888, MONO8)");
        return;
    }
    const std::uint32_t outStride = *peek<st::OUT_STRIDE>();
    const unsigned next = st::OUT_INDEX::NEXT::get(*peek<st::OUT_INDEX>());
    const std::uint64_t outAddr = *peek<st::OUT_ADDR>(std::uint32_t(next));
    auto out = memory_.map(outAddr, std::size_t(outStride) * height);
    if (outStride < width * outBpp || outStride % 64 || outAddr % 64 || !out) {
        stop(st::ERR_CODE::CODE::DDR_WRITE, "framebuffer " + std::to_string(next) + " at " +
                                                hex(outAddr, 8) + " stride " +
                                                std::to_string(outStride) + " cannot hold " +
                                                std::to_string(width) + "x" +
                                                std::to_string(height) + " pixels");
        return;
    }
    std::uint64_t readBytes = lutSize;
    const std::uint32_t sigmaR = hdr::SIGMA_R::read(bytes); // u0.16, 0: no range term
    if (!runPixels(entries, k, cameras, sigmaR, *out, outStride, readBytes))
        return;

    const std::uint32_t outIndex = *peek<st::OUT_INDEX>();
    if (st::OUT_INDEX::AUTO_FLIP::get(outIndex))
        (void)hwSet<st::OUT_INDEX>(st::OUT_INDEX::NEXT::set(outIndex, next ^ 1u));
    // One output pixel per core clock plus the LUT header burst.
    (void)hwSet<st::PERF_CYCLES>(static_cast<std::uint32_t>(std::uint64_t(width) * height + headerBytes / 8));
    (void)hwSet<st::PERF_DDR_RD_BYTES>(static_cast<std::uint32_t>(std::min<std::uint64_t>(readBytes, 0xffffffffu)));
    (void)hwSet<st::PERF_DDR_WR_BYTES>(static_cast<std::uint32_t>(std::uint64_t(width) * height * outBpp));
    (void)hwSet<st::PERF_FRAMES>(*peek<st::PERF_FRAMES>() + 1);
    (void)hwSet<st::HDR_STAT_COVERED>(static_cast<std::uint32_t>(frameStats_.covered));
    (void)hwSet<st::HDR_STAT_CLIP_HIGH>(static_cast<std::uint32_t>(frameStats_.clipHigh));
    (void)hwSet<st::HDR_STAT_CLIP_LOW>(static_cast<std::uint32_t>(frameStats_.clipLow));
    (void)hwSet<st::HDR_STAT_RAD_MIN>(static_cast<std::uint32_t>(frameStats_.radMin == ~0ull ? 0 : std::min<std::uint64_t>(frameStats_.radMin, 0xffffffffu)));
    (void)hwSet<st::HDR_STAT_RAD_MAX>(static_cast<std::uint32_t>(std::min<std::uint64_t>(frameStats_.radMax >> 8, 0xffffffffu)));
    (void)hwSet<st::ERR_CODE>(0);
    (void)hwSet<st::STATUS>(st::STATUS::DONE::mask | st::STATUS::LUT_VALID::mask);
    (void)hwSet<st::IRQ_STATUS>(*peek<st::IRQ_STATUS>() | st::IRQ_STATUS::DONE::mask);
    if (st::IRQ_ENABLE::DONE::get(*peek<st::IRQ_ENABLE>()) && raiseIrq_)
        raiseIrq_();
}

bool StitcherModel::runPixels(std::span<const std::uint8_t> entries, unsigned k, unsigned cameras,
                              std::uint32_t sigmaR, std::span<std::uint8_t> out, std::uint32_t outStride,
                              std::uint64_t& readBytes)
{
    const std::uint32_t ctrl = *peek<st::CTRL>();
    const bool bilinear = st::CTRL::BILINEAR::get(ctrl);
    const std::uint32_t camSize = *peek<st::CAM_SIZE>();
    const int camW = int(st::CAM_SIZE::WIDTH::get(camSize));
    const int camH = int(st::CAM_SIZE::HEIGHT::get(camSize));
    const std::uint32_t camStride = *peek<st::CAM_STRIDE>();
    const std::uint32_t levels = *peek<st::SOURCE_LEVELS>();
    const std::int64_t black = st::SOURCE_LEVELS::BLACK::get(levels);
    const std::int64_t fullScale = (std::int64_t(1) << st::SOURCE_LEVELS::BITS::get(levels)) - 1 - black;
    const std::uint32_t tonemapCtrl = *peek<st::TONEMAP_CTRL>();
    const bool tonemap = st::CTRL::TONEMAP_ENABLE::get(ctrl);
    const auto op = st::TONEMAP_CTRL::OPERATOR::get(tonemapCtrl);
    const bool gamma = st::TONEMAP_CTRL::GAMMA_ENABLE::get(tonemapCtrl);
    const std::uint64_t scale = *peek<st::TONEMAP_SCALE>();
    const std::uint64_t white = std::max<std::uint32_t>(*peek<st::TONEMAP_WHITE>(), 1);
    const auto pixel = st::OUT_FORMAT::PIXEL::get(*peek<st::OUT_FORMAT>());
    const unsigned outBpp = pixel == st::OUT_FORMAT::PIXEL::RGB888 ? 3 : pixel == st::OUT_FORMAT::PIXEL::XRGB8888 ? 4 : 1;
    if (tonemap && op > st::TONEMAP_CTRL::OPERATOR::LOG)
        return stop(st::ERR_CODE::CODE::LUT_FORMAT, "tone-mapping operator " + std::to_string(op) + " does not exist");
    if (fullScale <= 0 || camW <= 0 || camH <= 0 || camStride < std::uint32_t(camW) * 6)
        return stop(st::ERR_CODE::CODE::BAD_GEOMETRY, "source geometry " + std::to_string(camW) +
                                                          "x" + std::to_string(camH) + " stride " +
                                                          std::to_string(camStride) +
                                                          " or levels are invalid");
    // HDR front end (see stitcher_model.hpp): f^-1 table, 1/dt per camera, code weights.
    const bool hdr = st::CTRL::HDR_ENABLE::get(ctrl);
    const std::uint32_t hdrCtrl = *peek<st::HDR_CTRL>();
    const auto weightMode = st::HDR_CTRL::WEIGHT::get(hdrCtrl);
    if (hdr && weightMode > st::HDR_CTRL::WEIGHT::FLAT)
        return stop(st::ERR_CODE::CODE::LUT_FORMAT, "HDR weight mode " + std::to_string(weightMode) + " does not exist");
    // Multi-band blending (multiband.md): levels 1..6, not with the HDR merge (its per-code
    // weights have no place in the pyramids yet).
    const std::uint32_t mbCtrl = *peek<st::MB_CTRL>();
    const bool multiband = st::MB_CTRL::ENABLE::get(mbCtrl);
    const int mbLevels = int(st::MB_CTRL::LEVELS::get(mbCtrl));
    if (multiband && (hdr || mbLevels < kernels::multiband::kMinLevels || mbLevels > kernels::multiband::kMaxLevels))
        return stop(st::ERR_CODE::CODE::BAD_GEOMETRY,
                    hdr ? "multi-band blending with the HDR merge is not modelled"
                        : "MB_CTRL.LEVELS " + std::to_string(mbLevels) + " is not 1..6");
    const std::uint32_t clip = *peek<st::HDR_CLIP>();
    const std::int64_t clipLow = st::HDR_CLIP::LOW::get(clip), clipHigh = st::HDR_CLIP::HIGH::get(clip);
    const std::int64_t whiteCode = (std::int64_t(1) << st::SOURCE_LEVELS::BITS::get(levels)) - 1;
    std::vector<std::uint64_t> inverse(4096); // u8.24 per code: the table or the linear path
    for (std::size_t z = 0; z < 4096; ++z)
        inverse[z] = st::HDR_CTRL::RESPONSE_ENABLE::get(hdrCtrl)
                         ? response_[z]
                         : std::uint64_t(std::max<std::int64_t>(std::min<std::int64_t>(std::int64_t(z), whiteCode) - black, 0)) * (1u << 24) / std::uint64_t(fullScale);
    std::vector<std::uint32_t> codeWeight(4096); // u1.8, 256 = 1
    for (std::size_t zi = 0; zi < 4096; ++zi) {
        const std::int64_t z = std::int64_t(zi), t = z - black;
        std::int64_t w = 256;
        if (weightMode == st::HDR_CTRL::WEIGHT::HAT)
            w = std::clamp<std::int64_t>(2 * 256 * std::min(t, fullScale - t) / fullScale, 0, 256);
        else if (weightMode == st::HDR_CTRL::WEIGHT::SAT)
            w = std::clamp<std::int64_t>(8 * 256 * (fullScale - t) / fullScale, 0, 256);
        if (weightMode != st::HDR_CTRL::WEIGHT::FLAT && z >= clipHigh)
            w = 0;
        codeWeight[zi] = std::uint32_t(w);
    }
    // The linear path's (s - black) * 65536 / fullScale per interpolated code s, a division
    // per channel and contribution otherwise; codes past 12 bits (not from the receivers) divide.
    const auto linearOf = [&](std::int64_t s) {
        return std::uint64_t(std::max<std::int64_t>(s - black, 0) * 65536 / fullScale);
    };
    std::vector<std::uint64_t> linear(4096);
    for (std::size_t z = 0; z < linear.size(); ++z)
        linear[z] = linearOf(std::int64_t(z));
    std::array<std::uint64_t, 8> invExposure{};
    for (unsigned c = 0; c < 8; ++c)
        invExposure[c] = *peek<st::HDR_INV_EXPOSURE>(std::uint32_t(c));
    std::vector<std::span<const std::uint8_t>> sources(cameras);
    for (unsigned c = 0; c < cameras && c < 8; ++c) {
        auto frame = memory_.map(*peek<st::CAM_BASE>(std::uint32_t(c)), std::size_t(camStride) * camH);
        if (frame)
            sources[c] = *frame;
    }
    const std::uint32_t width = *peek<st::OUT_WIDTH>(), height = *peek<st::OUT_HEIGHT>();
    // A contribution's source taps: the texel at or left-above its subpixel position, the
    // next one right and down (clamped to the source), 4-bit weights; nearest: one texel.
    struct Taps {
        int x0, y0, x1, y1, fx, fy;
    };
    const auto tapsOf = [&](std::uint64_t word) {
        const auto x = std::uint32_t(ent::X::get(word)), y = std::uint32_t(ent::Y::get(word));
        int x0 = int(x >> 4), y0 = int(y >> 4);
        int fx = int(x & 15), fy = int(y & 15);
        if (!bilinear) {
            x0 = int((x + 8) >> 4);
            y0 = int((y + 8) >> 4);
            fx = fy = 0;
        }
        const int x1 = std::min(x0 + 1, camW - 1), y1 = std::min(y0 + 1, camH - 1);
        return Taps{std::min(x0, camW - 1), std::min(y0, camH - 1), x1, y1, fx, fy};
    };
    // The interpolated code of channel ch: (sum of taps x weights + 128) >> 8.
    const auto sampleCode = [&](std::span<const std::uint8_t> src, const Taps& t, int ch) {
        auto texel = [&](int tx, int ty) {
            const std::size_t at = std::size_t(ty) * camStride + std::size_t(tx) * 6 + std::size_t(ch) * 2;
            return std::int64_t(le16(src.data() + at));
        };
        return (texel(t.x0, t.y0) * (16 - t.fx) * (16 - t.fy) + texel(t.x1, t.y0) * t.fx * (16 - t.fy) +
                texel(t.x0, t.y1) * (16 - t.fx) * t.fy + texel(t.x1, t.y1) * t.fx * t.fy + 128) >> 8;
    };
    // The weighted-sum path's linear value of one contribution (u16.16 times its gain).
    const auto linearRgb = [&](std::uint64_t word, std::span<const std::uint8_t> src) {
        const Taps taps = tapsOf(word);
        const std::uint64_t gain = ent::GAIN::get(word);
        std::array<std::uint64_t, 3> r{};
        for (int ch = 0; ch < 3; ++ch) {
            const std::int64_t s = sampleCode(src, taps, ch);
            r[std::size_t(ch)] = ((s < 4096 ? linear[std::size_t(s)] : linearOf(s)) * gain) >> 8;
        }
        return r;
    };
    // Adaptive Gaussian: in GAUSSIAN blend mode without the HDR merge, with a sigma_r in
    // the header, the pixels whose slot 0 has the range bit weigh each contribution by
    // its intensity's distance to the strongest one's. 1 / sigma_r once per frame.
    const bool adaptive = st::CTRL::BLEND::get(ctrl) == st::CTRL::BLEND::GAUSSIAN && !hdr && sigmaR > 0 &&
                          k <= rangeMaxSlots;
    const std::uint64_t rangeRecip = adaptive ? ((std::uint64_t(1) << 32) + sigmaR / 2) / sigmaR : 0;

    // log2(v) of a u16.16 value v >= 1 as u5.16: exponent from the leading
    // one, mantissa from the 1025-entry table, linear between its entries.
    auto log2Fixed = [&](std::uint64_t v) -> std::uint64_t {
        const int msb = 63 - std::countl_zero(v);
        const std::uint64_t exponent = std::uint64_t(msb - 16);
        const std::uint64_t mant = msb >= 26 ? (v >> (msb - 26)) & 0x3ffffff : (v << (26 - msb)) & 0x3ffffff; // 26 fraction bits
        const std::size_t i = std::size_t(mant >> 16);
        const std::uint64_t f = mant & 0xffff;
        const std::uint64_t m = (log2Table_[i] * (65536 - f) + log2Table_[i + 1] * f) >> 16;
        return (exponent << 16) + m;
    };
    const std::uint64_t logWhite = std::max<std::uint64_t>(log2Fixed(65536 + white), 1);
    const std::uint64_t white2 = std::max<std::uint64_t>((white * white) >> 16, 1); // Lw^2, u16.16

    // Per channel value (u16.16 radiance) -> output code.
    auto toCode = [&](std::uint64_t r) -> std::uint8_t {
        r = std::min<std::uint64_t>(r * scale >> 16, std::uint64_t(1) << 40);
        std::uint64_t t; // u0.16 display value
        if (!tonemap) {
            t = std::min<std::uint64_t>(r, 65535);
        } else if (op == st::TONEMAP_CTRL::OPERATOR::CLIP) {
            t = std::min<std::uint64_t>((r << 16) / white, 65535);
        } else if (op == st::TONEMAP_CTRL::OPERATOR::REINHARD) {
            // r (1 + r / W^2) / (1 + r), all u16.16 (r capped at 2^24).
            const std::uint64_t x = std::min<std::uint64_t>(r, std::uint64_t(1) << 24);
            const std::uint64_t num = x * (65536 + std::min<std::uint64_t>((x << 16) / white2, std::uint64_t(1) << 24)) >> 16;
            t = std::min<std::uint64_t>((num << 16) / (65536 + x), 65535);
        } else { // LOG: log2(1 + r) / log2(1 + W)
            t = std::min<std::uint64_t>((log2Fixed(65536 + r) << 16) / logWhite, 65535);
        }
        if (gamma)
            return gammaTable_[static_cast<std::size_t>(t >> 4)];
        return static_cast<std::uint8_t>((t * 255 + 32767) / 65535);
    };

    // Multi-band: each camera's linear values and slot-0 mask, through the pyramids; the
    // pixel loop below then writes the blend instead of the weighted sum (and keeps the
    // statistics). A camera index past the sources is the pixel loop's error to report.
    const kernels::multiband::Plane* blendedMb = nullptr;
    if (multiband) {
        // The blender and the camera planes are kept from frame to frame (no page faults
        // on 100 MB of fresh memory every frame).
        if (!mb_ || mb_->width() != int(width) || mb_->height() != int(height) || mb_->levels() != mbLevels)
            mb_ = std::make_unique<kernels::multiband::Blender>(int(width), int(height), mbLevels);
        mb_->reset();
        kernels::multiband::Plane& rgb = mbRgb_;
        kernels::multiband::Plane& mask = mbMask_;
        const std::size_t pixels = std::size_t(width) * height;
        for (unsigned c = 0; c < cameras && c < sources.size(); ++c) {
            if (sources[c].empty())
                continue;
            if (rgb.width != int(width) || rgb.height != int(height)) {
                rgb = kernels::multiband::Plane(int(width), int(height), 3);
                mask = kernels::multiband::Plane(int(width), int(height), 1);
            } else {
                std::fill(rgb.samples.begin(), rgb.samples.end(), 0);
                std::fill(mask.samples.begin(), mask.samples.end(), 0);
            }
            bool contributes = false;
            for (std::size_t p = 0; p < pixels; ++p) {
                const std::uint8_t* e = entries.data() + p * k * lutfmt::ENTRY_BYTES;
                bool first = true;
                for (unsigned slot = 0; slot < k; ++slot, e += lutfmt::ENTRY_BYTES) {
                    const std::uint64_t word = lutfmt::loadLe<std::uint64_t>(e);
                    const auto cam = unsigned(ent::CAMERA::get(word));
                    if (cam == ent::CAMERA::empty)
                        continue;
                    if (cam == c) {
                        const auto r = linearRgb(word, sources[c]);
                        for (std::size_t ch = 0; ch < 3; ++ch)
                            rgb.samples[3 * p + ch] = std::int32_t(r[ch]);
                        if (first)
                            mask.samples[p] = kernels::multiband::kMaskOne;
                        contributes = true;
                    }
                    first = false;
                }
            }
            if (contributes)
                mb_->add(rgb, mask);
        }
        blendedMb = &mb_->result();
    }

    std::atomic<bool> badIndex{false};
    std::atomic<std::uint64_t> fetched{0};
    std::vector<FrameStats> partial(std::max(1u, std::min(std::thread::hardware_concurrency(), 8u)));
    auto rows = [&](std::uint32_t v0, std::uint32_t v1, FrameStats& stats) {
        std::uint64_t localFetched = 0;
        for (std::uint32_t v = v0; v < v1; ++v) {
            std::uint8_t* line = out.data() + std::size_t(v) * outStride;
            for (std::uint32_t u = 0; u < width; ++u) {
                std::array<std::uint64_t, 3> acc{}, den{}, accLut{};
                bool any = false, allSat = true, allLow = true;
                const std::uint8_t* e = entries.data() + (std::size_t(v) * width + u) * k * lutfmt::ENTRY_BYTES;
                const bool ranged = adaptive && ent::RANGE::get(lutfmt::loadLe<std::uint64_t>(e)) != 0;
                // The range path holds each contribution's radiance until all are fetched.
                std::array<std::array<std::uint64_t, 3>, rangeMaxSlots> rangeR{};
                std::array<std::uint64_t, rangeMaxSlots> rangeWeight{};
                unsigned rangeCount = 0;
                for (unsigned slot = 0; slot < k; ++slot, e += lutfmt::ENTRY_BYTES) {
                    const std::uint64_t word = lutfmt::loadLe<std::uint64_t>(e);
                    const auto cam = unsigned(ent::CAMERA::get(word));
                    if (cam == ent::CAMERA::empty)
                        continue;
                    if (cam >= cameras || sources[cam].empty()) {
                        badIndex = true;
                        continue;
                    }
                    const std::uint64_t weight = ent::WEIGHT::get(word);
                    const std::uint64_t gain = ent::GAIN::get(word);
                    const Taps taps = tapsOf(word);
                    const auto& src = sources[cam];
                    localFetched += bilinear ? 24 : 6;
                    any = true;
                    bool sat = false, low = true;
                    std::array<std::int64_t, 3> code{};
                    for (int ch = 0; ch < 3; ++ch) {
                        const std::int64_t s = sampleCode(src, taps, ch);
                        code[std::size_t(ch)] = std::min<std::int64_t>(s, 4095);
                        sat = sat || s >= clipHigh;
                        low = low && s <= clipLow;
                        if (!hdr) {
                            std::uint64_t r = s < 4096 ? linear[std::size_t(s)] : linearOf(s);
                            r = (r * gain) >> 8;
                            if (ranged)
                                rangeR[rangeCount][std::size_t(ch)] = r;
                            else
                                acc[std::size_t(ch)] += r * weight;
                        }
                    }
                    if (ranged)
                        rangeWeight[rangeCount++] = weight;
                    // Radiance f^-1(Z) / dt as u8.24 (saturating), for the merge and the statistics.
                    auto radiance24 = [&](std::int64_t z) {
                        const std::uint64_t a = inverse[std::size_t(z)], b = invExposure[cam];
                        return a != 0 && b > ~0ull / a ? ~0ull >> 16 : (a * b) >> 16;
                    };
                    if (hdr)
                        for (std::size_t ch = 0; ch < 3; ++ch) {
                            const std::uint64_t r = std::min<std::uint64_t>(radiance24(code[ch]) >> 8, 0xffffffffu) * gain >> 8; // u16.16
                            const std::uint64_t w = weight * codeWeight[std::size_t(code[ch])];
                            acc[ch] += r * w;
                            den[ch] += w;
                            accLut[ch] += r * weight;
                        }
                    allSat = allSat && sat;
                    allLow = allLow && low;
                    if (!sat && !low) {
                        const std::uint64_t g = radiance24(code[1]);
                        if (g > 0)
                            stats.radMin = std::min(stats.radMin, g);
                        stats.radMax = std::max(stats.radMax, g);
                    }
                }
                if (ranged && rangeCount > 0) {
                    // Intensity Y = (R + 2G + B) / 4 of each contribution's u16.16 radiance;
                    // the reference is the first fetched, slot 0, the strongest LUT weight.
                    std::array<std::uint64_t, rangeMaxSlots> combined{}; // LUT weight x range weight, u2.28
                    std::uint64_t total = 0;
                    const auto luma = [&](unsigned i) {
                        return (rangeR[i][0] + 2 * rangeR[i][1] + rangeR[i][2]) >> 2;
                    };
                    const std::uint64_t reference = luma(0);
                    for (unsigned i = 0; i < rangeCount; ++i) {
                        const std::uint64_t y = luma(i);
                        const std::uint64_t d = y > reference ? y - reference : reference - y;
                        const std::uint64_t index = std::min<std::uint64_t>(
                            (d * rangeRecip + (std::uint64_t(1) << 26)) >> 27, rangeRomEntries - 1);
                        combined[i] = rangeWeight[i] * rangeTable_[index];
                        total += combined[i];
                    }
                    // Back to u1.14 weights that sum to exactly 1.0: each but the reference
                    // truncated, the reference takes the rest.
                    std::uint64_t others = 0;
                    for (unsigned i = 1; i < rangeCount; ++i) {
                        const std::uint64_t w = total ? (combined[i] << 14) / total : rangeWeight[i];
                        others += w;
                        for (std::size_t ch = 0; ch < 3; ++ch)
                            acc[ch] += rangeR[i][ch] * w;
                    }
                    const std::uint64_t w0 = total ? 16384 - others : rangeWeight[0];
                    for (std::size_t ch = 0; ch < 3; ++ch)
                        acc[ch] += rangeR[0][ch] * w0;
                }
                if (any) {
                    ++stats.covered;
                    stats.clipHigh += allSat ? 1 : 0;
                    stats.clipLow += allLow ? 1 : 0;
                }
                std::array<std::uint64_t, 3> value{};
                for (std::size_t ch = 0; ch < 3; ++ch)
                    value[ch] = !hdr ? acc[ch] >> 14 : den[ch] ? acc[ch] / den[ch] : accLut[ch] >> 14;
                if (multiband && any)
                    for (std::size_t ch = 0; ch < 3; ++ch)
                        value[ch] = std::uint64_t(blendedMb->at(int(u), int(v), int(ch)));
                std::uint8_t* px = line + std::size_t(u) * outBpp;
                const std::uint8_t rgb[3] = {toCode(value[0]), toCode(value[1]), toCode(value[2])};
                if (outBpp == 1) {
                    px[0] = static_cast<std::uint8_t>((rgb[0] * 54 + rgb[1] * 183 + rgb[2] * 19 + 128) >> 8);
                } else if (outBpp == 3) {
                    px[0] = rgb[0];
                    px[1] = rgb[1];
                    px[2] = rgb[2];
                } else { // XRGB8888 little-endian: B G R X
                    px[0] = rgb[2];
                    px[1] = rgb[1];
                    px[2] = rgb[0];
                    px[3] = 0xff;
                }
            }
        }
        fetched += localFetched;
    };
    const unsigned threads = std::max(1u, std::min(std::thread::hardware_concurrency(), 8u));
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
        pool.emplace_back(rows, height * t / threads, height * (t + 1) / threads, std::ref(partial[t]));
    for (auto& thread : pool)
        thread.join();
    frameStats_ = {};
    for (const auto& p : partial) {
        frameStats_.covered += p.covered;
        frameStats_.clipHigh += p.clipHigh;
        frameStats_.clipLow += p.clipLow;
        frameStats_.radMin = std::min(frameStats_.radMin, p.radMin);
        frameStats_.radMax = std::max(frameStats_.radMax, p.radMax);
    }
    readBytes += fetched;
    if (badIndex)
        return stop(st::ERR_CODE::CODE::CAM_INDEX, "a LUT entry names a camera without a source "
                                                   "frame (index >= " + std::to_string(cameras) + ")");
    return true;
}

} // namespace camhead::hal::emu
