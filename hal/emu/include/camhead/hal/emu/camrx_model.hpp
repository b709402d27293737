// Model of the camera receiver IP: frames into a DDR ring, statistics, errors.
#pragma once

#include "camhead/hal/emu/imx219_model.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/register_file.hpp"

#include <array>
#include <cstdint>

namespace camhead::hal::emu {

// Receives a sensor's frames. With a RAW format and a Bayer order it
// demosaics (bilinear) and writes RGB, three little-endian 16-bit samples per
// pixel; with a MONO format it writes one 16-bit sample per pixel. Values stay
// in the sensor's codes (linear). Each frame goes to the next of the three
// ring slots; then statistics (on the raw samples) and counters update.
class CamrxModel final : public RegisterFileModel {
public:
    CamrxModel(std::string instance, const regs::IpCore& ip, EmuMemory& memory);

    // Bytes per pixel the receiver writes for the programmed format (0: invalid).
    unsigned outputBytesPerPixel() const;

    // A frame arrives from the sensor. Dropped while disabled; a geometry or
    // format mismatch sets SYNC_LOST, a bad ring programming sets OVERFLOW;
    // neither is written. The returned error says why (for logs and tests).
    Status receive(const RawFrame& frame);

    std::uint64_t framesDropped() const { return dropped_; }

private:
    Status onWrite(const regs::Register& reg, std::uint32_t before, std::uint32_t after) override;
    void flagError(std::uint32_t flagMask);
    // The statistics of a frame's raw samples (histogram of the six most
    // significant bits, sum, clip counts), accumulated while it is written.
    struct Statistics {
        std::array<std::uint32_t, 64> histogram{};
        std::uint64_t sum = 0;
        std::uint32_t clipLow = 0, clipHigh = 0;
    };
    void publishStatistics(const Statistics& stats, std::size_t pixels);
    // Writes the frame into the slot; with statsBits (the sample width, 0: no
    // statistics) also adds up `stats` from each row while it is in cache.
    Status writeFrame(const RawFrame& frame, std::span<std::uint8_t> slot, std::uint32_t stride,
                      unsigned statsBits, Statistics& stats);

    EmuMemory& memory_;
    std::uint32_t slot_ = 0;
    std::uint64_t dropped_ = 0;
};

} // namespace camhead::hal::emu
