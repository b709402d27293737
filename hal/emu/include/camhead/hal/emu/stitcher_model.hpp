// Golden model of the stitcher IP: executes a LUT from DDR with the documented fixed-point datapath.
#pragma once

#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/kernels/multiband.hpp"

#include <functional>
#include <memory>
#include <vector>

namespace camhead::hal::emu {

// On CTRL.START the model reads the LUT (header included) at LUT_ADDR,
// checks its header against the registers and its entry CRC against
// LUT_CRC_EXPECTED, then walks the panorama. Per output pixel and channel
// (fpga-bitstreams/panohead/hdr-datapath.md has the widths and rounding):
//
//   s   = bilinear fetch at (x, y) u12.4 of RGB48 source codes, 4-bit weights,
//         rounded (nearest when CTRL.BILINEAR is 0)
//   LDR (HDR_ENABLE 0):
//   r   = max(s - BLACK, 0) * 2^16 / (2^BITS - 1 - BLACK)      u16.16 radiance
//   r   = r * gain >> 8                                       (vignetting, u2.8)
//   acc = sum over contributions of r * weight                (weights u1.14)
//   r   = acc >> 14
//   adaptive Gaussian (CTRL.BLEND GAUSSIAN, HDR_ENABLE 0, header sigma_r > 0, the
//   pixel's slot-0 range bit 38 set): weight *= RANGE[round(32 |Y - Y0| / sigma_r)],
//   Y = (R + 2G + B) / 4 of r, Y0 slot 0's, RANGE = exp(-x^2 / 2) u1.14 (256 entries);
//   renormalized to sum to 16384 (others truncated, slot 0 the rest), then as above
//   HDR (HDR_ENABLE 1):
//   E   = finv[s] * HDR_INV_EXPOSURE[cam] >> 24, * gain >> 8  u16.16 radiance;
//         finv the RESPONSE_DATA table (u8.24) or the linear path above
//   w   = weight (u1.14) * h(s) (u1.8: HAT, SAT or FLAT; 0 at or above HDR_CLIP.HIGH)
//   r   = sum E w / sum w, or sum E weight >> 14 when every w is 0
//   then r = r * TONEMAP_SCALE >> 16 and
//   t   = CLIP: min(r / W, 1); REINHARD: r (1 + r / W^2) / (1 + r);
//         LOG: log2(1 + r) / log2(1 + W), all fixed point; W = TONEMAP_WHITE
//         (no tone mapping: min(r, 1))
//   out = round(255 * srgb(t)) with GAMMA_ENABLE, else round(255 * t)
//
// into framebuffer OUT_ADDR[OUT_INDEX.NEXT] as RGB888, XRGB8888 or MONO8.
// Frame statistics before tone mapping (HDR_STAT_*): covered pixels, those
// whose every contribution was saturated (a channel >= HDR_CLIP.HIGH) or at
// the noise floor (every channel <= HDR_CLIP.LOW), and the smallest and
// largest green radiance finv[s] / dt of a correctly exposed contribution.
// Configurations it does not model (YUYV) stop the frame with an error code
// rather than producing a guess.
class StitcherModel final : public RegisterFileModel {
public:
    StitcherModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory,
                  unsigned maxK, std::function<void()> raiseIrq);

    // Why the last frame stopped, in words (empty after a good frame).
    const std::string& lastError() const { return lastError_; }

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void runFrame();
    bool stop(std::uint32_t code, std::string why);
    bool runPixels(std::span<const std::uint8_t> entries, unsigned k, unsigned cameras, std::uint32_t sigmaR,
                   std::span<std::uint8_t> out, std::uint32_t outStride, std::uint64_t& readBytes);

    EmuMemory& memory_;
    unsigned maxK_;
    std::function<void()> raiseIrq_;
    std::string lastError_;
    struct FrameStats {
        std::uint64_t covered = 0, clipHigh = 0, clipLow = 0;
        std::uint64_t radMin = ~0ull, radMax = 0; // u8.24
    };

    std::vector<std::uint8_t> gammaTable_; // 4096 entries of u0.12 -> sRGB code
    std::vector<std::uint32_t> response_;  // RESPONSE_DATA: 4096 entries of u8.24
    std::vector<std::uint32_t> log2Table_; // log2(1 + i / 1024), u0.16
    std::vector<std::uint16_t> rangeTable_; // exp(-(i / 32)^2 / 2), u1.14: the range term's ROM
    FrameStats frameStats_;
    // The LUT entries whose CRC was last computed, and that CRC: a frame over the same
    // bytes (compared in full, so any write to the LUT is seen) reuses it. Costs one copy
    // of the entries (33.5 MB at 2048x1024, K = 2).
    std::vector<std::uint8_t> checkedEntries_;
    // MB_CTRL: the multi-band blender and one camera's image and mask, kept between frames.
    std::unique_ptr<kernels::multiband::Blender> mb_;
    kernels::multiband::Plane mbRgb_, mbMask_;
    std::uint32_t checkedCrc_ = 0;
};

} // namespace camhead::hal::emu
