// EDID parser: the base block (VESA E-EDID 1.3/1.4) and CTA-861 extension blocks.
#pragma once

#include "camhead/output/timing.hpp"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace camhead::output {

struct RangeLimits {
    int minVerticalHz = 0;
    int maxVerticalHz = 0;
    int minHorizontalKhz = 0;
    int maxHorizontalKhz = 0;
    int maxPixelClockMhz = 0; // 0: not given
};

struct HdmiVendorBlock {
    std::uint16_t physicalAddress = 0; // 0x1000 = 1.0.0.0
    bool deepColor30 = false;
    bool deepColor36 = false;
    bool deepColor48 = false;
    bool deepColorYcbcr444 = false;
    int maxTmdsClockMhz = 0; // 0: not given
    std::vector<int> hdmiVics;
};

struct CtaExtension {
    int revision = 0;
    bool underscan = false;
    bool basicAudio = false;
    bool ycbcr444 = false;
    bool ycbcr422 = false;
    int nativeDetailedModes = 0;
    std::vector<int> svds;        // VICs in descriptor order
    std::vector<int> nativeVics;  // VICs flagged native
    std::vector<int> unknownVics; // VICs outside the timing table (listed, not used)
    std::optional<HdmiVendorBlock> hdmi;
    std::vector<VideoTiming> detailed;
};

struct Edid {
    int version = 0;
    int revision = 0;
    std::string manufacturer; // three letters, "DEL"
    std::uint16_t productCode = 0;
    std::uint32_t serialNumber = 0;
    int weekOfManufacture = 0;
    int yearOfManufacture = 0;
    bool digital = false;
    bool ycbcr444 = false; // base block colour encodings (EDID 1.4 digital)
    bool ycbcr422 = false;
    std::string monitorName;
    std::string serialString;
    std::optional<RangeLimits> rangeLimits;
    // Every detailed timing descriptor of the base block, in order; the
    // first is the preferred timing (mandatory since EDID 1.3).
    std::vector<VideoTiming> detailed;
    std::vector<NamedTiming> established;
    std::vector<NamedTiming> standard;
    std::vector<CtaExtension> cta;
    int extensionBlocks = 0;
    // Things the parser skipped, in words ("block 2: extension tag 0x70 not parsed").
    std::vector<std::string> notes;

    std::optional<VideoTiming> preferred() const;
    bool supportsYcbcr444() const;
    bool supportsYcbcr422() const;
    bool isHdmi() const; // a CTA block carries the HDMI vendor block
    // Every mode the sink announces, in edid-decode's order (established,
    // standard, base DTDs, then per CTA block SVDs, HDMI VICs, DTDs).
    std::vector<NamedTiming> modes() const;
};

// Parses a whole EDID (128 bytes times 1 + extension count). Errors
// (Errc::parse) name the block, byte offset and problem: short blob, bad
// header, bad checksum, inconsistent detailed timing, CTA block layout.
Result<Edid> parseEdid(std::span<const std::uint8_t> bytes);

// The largest EDID: the base block and 255 extension blocks.
inline constexpr std::size_t kMaxEdidBytes = 128 * 256;

// Reads an EDID dump of exactly 128 x (1 + extensions) bytes (trailing data is refused,
// a file above kMaxEdidBytes is not read past the cap). Errors name the file once.
Result<Edid> readEdidFile(const std::filesystem::path& path);

} // namespace camhead::output
