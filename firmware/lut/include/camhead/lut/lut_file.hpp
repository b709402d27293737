// The binary LUT file of fpga-bitstreams/panohead/lut-format.md: writer, verifying reader, atomic save.
#pragma once

#include "camhead/hal/result.hpp"
#include "camhead/lut/lut.hpp"

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace camhead::lut {

struct LutFormat {
    static constexpr std::uint32_t kMagic = 0x54554c43; // "CLUT" in file order
    static constexpr std::uint16_t kVersion = 1;        // panohead capability lut_format_version
    static constexpr std::size_t kFixedHeaderBytes = 128;
    static constexpr std::size_t kCameraRecordBytes = 32;
    static constexpr std::size_t kAlignment = 64;
    static constexpr std::size_t kEntryBytes = 8;
    static constexpr int kMaxK = 4;
    static constexpr std::size_t kMaxCameras = 63;

    // Header size for `cameras` cameras: 128 + 32 per camera, rounded up to 64.
    static std::size_t headerBytes(std::size_t cameras);
};

// The bytes of `lut`: same LUT, same bytes. Refuses a LUT the format cannot
// hold (K, camera count, id length, entry count).
Result<std::vector<std::uint8_t>> serializeLut(const Lut& lut);

// Reads and verifies every header field, both CRCs, the size and every entry
// (camera indices, unity-sum weights); `source` names the data in errors.
Result<Lut> parseLut(std::span<const std::uint8_t> bytes, const std::string& source);

Result<Lut> readLutFile(const std::filesystem::path& file);

// Writes `bytes` to `file` through a temporary file in the same folder that is
// renamed over it, so a failure never leaves a half-written file.
Status writeFileAtomically(const std::filesystem::path& file, std::span<const std::uint8_t> bytes);

} // namespace camhead::lut
