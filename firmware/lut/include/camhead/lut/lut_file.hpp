// The binary LUT file of fpga-bitstreams/panohead/lut-format.md: writer, verifying reader, atomic save.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/regs/lut_format.hpp" // generated from fpga-bitstreams/panohead/lut-header.json

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace camhead::lut {

// The format's constants, from the generated layout (namespace lutfmt).
struct LutFormat {
    static constexpr std::uint32_t kMagic = lutfmt::MAGIC; // "CLUT" in file order
    static constexpr std::uint16_t kVersion = lutfmt::VERSION; // panohead capability lut_format_version
    static constexpr std::size_t kFixedHeaderBytes = lutfmt::FIXED_HEADER_BYTES;
    static constexpr std::size_t kCameraRecordBytes = lutfmt::CAMERA_RECORD_BYTES;
    static constexpr std::size_t kAlignment = lutfmt::ALIGNMENT;
    static constexpr std::size_t kEntryBytes = lutfmt::ENTRY_BYTES;
    static constexpr int kMaxK = int(lutfmt::MAX_K);
    static constexpr std::size_t kMaxCameras = lutfmt::MAX_CAMERAS;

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

// A v1 file's header only (every header field, its CRC, the camera records) and the file's
// size against the size it declares; the entries are neither read nor checked (their CRC
// neither): the grid, K and cameras without reading 16 B per output pixel.
Result<Lut> readLutHeaderFile(const std::filesystem::path& file);

} // namespace camhead::lut
