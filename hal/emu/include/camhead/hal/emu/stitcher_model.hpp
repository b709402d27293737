// Golden model of the stitcher IP: executes a LUT from DDR with the documented fixed-point datapath.
#pragma once

#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/register_file.hpp"

#include <functional>
#include <vector>

namespace camhead::hal::emu {

// On CTRL.START the model reads the LUT (header included) at LUT_ADDR,
// checks its header against the registers and its entry CRC against
// LUT_CRC_EXPECTED, then walks the panorama. Per output pixel and channel:
//
//   s   = bilinear fetch at (x, y) u12.4 of RGB48 source codes, 4-bit weights,
//         rounded (nearest when CTRL.BILINEAR is 0)
//   r   = max(s - BLACK, 0) * 2^16 / (2^BITS - 1 - BLACK)      u16.16 radiance
//   r   = r * gain >> 8                                       (vignetting, u2.8)
//   acc = sum over contributions of r * weight                (weights u1.14)
//   r   = acc >> 14; r = r * TONEMAP_SCALE >> 16
//   t   = CLIP: min(r / TONEMAP_WHITE, 1); REINHARD: r (1 + r / W^2) / (1 + r)
//         (no tone mapping: min(r, 1))
//   out = round(255 * srgb(t)) with GAMMA_ENABLE, else round(255 * t)
//
// into framebuffer OUT_ADDR[OUT_INDEX.NEXT] as RGB888, XRGB8888 or MONO8.
// Configurations it does not model (HDR_ENABLE, YUYV, the LOG operator) stop
// the frame with an error code rather than producing a guess.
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
    bool runPixels(std::span<const std::uint8_t> entries, unsigned k, unsigned cameras,
                   std::span<std::uint8_t> out, std::uint32_t outStride, std::uint64_t& readBytes);

    EmuMemory& memory_;
    unsigned maxK_;
    std::function<void()> raiseIrq_;
    std::string lastError_;
    std::vector<std::uint8_t> gammaTable_; // 4096 entries of u0.12 -> sRGB code
};

} // namespace camhead::hal::emu
