// Partitioned LUTs (issue #22, the GigaEye II split): a rig's LUT over N cluster boards by
// camera ownership, the border band blended from per-board partial sums, the partition
// manifest, its verification, and a golden partitioned stitch. docs/lut-partition.md.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/lut/lut.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace camhead::lut {

// The output rectangle a board computes: columns u0 .. u0 + width - 1, rows v0 .. v0 + height - 1
// of the source panorama (the bounding box of every pixel it has a contribution to).
struct BoardRegion {
    int u0 = 0, v0 = 0, width = 0, height = 0;
    bool contains(int u, int v) const { return u >= u0 && v >= v0 && u < u0 + width && v < v0 + height; }
};

struct BoardPartition {
    std::vector<int> cameras; // source (global) camera index of each local camera 0..n-1
    BoardRegion region;
    Lut lut;                          // region.width x region.height, local camera indices
    std::uint64_t ownedPixels = 0;    // pixels whose slot 0 is one of its cameras
    std::uint64_t borderPixels = 0;   // border-band pixels it sends a partial record for
};

// The partition of one LUT. owner[p]: the board of pixel p's slot-0 (strongest) contribution,
// -1 for an uncovered pixel (the concentrator writes it black). boardsAt[p]: how many boards
// contribute to p; 2 or more is the border band.
struct Partition {
    GridParams grid; // the source LUT's
    int k = 1;
    std::uint64_t calibrationHash = 0;
    std::vector<BoardPartition> boards;
    std::vector<std::int8_t> owner;
    std::vector<std::uint8_t> boardsAt;
    std::uint64_t borderPixels = 0;
    std::uint64_t uncoveredPixels = 0;

    bool border(std::size_t pixel) const { return boardsAt[pixel] >= 2; }
};

// The filler contribution closing a border pixel's weights to 16384 in a board LUT (so that it
// stays a valid v1 LUT): local camera 0 at (0, 0) with vignetting gain 0, so it adds exactly
// nothing to the weighted sum. A real contribution never has gain 0 (partitionLut refuses one).
bool isFiller(const Contribution& c);

// Cameras 0..cameraCount-1 split into `boards` contiguous groups by index (group b takes
// floor(b C / N) .. floor((b + 1) C / N) - 1).
std::vector<std::vector<int>> contiguousAssignment(int cameraCount, int boards);

// Partitions `source` over the boards of `assignment` (every camera of the LUT on exactly one
// board). Refuses an adaptive Gaussian LUT (sigma_r > 0 with range bits: the range term needs
// every contribution of a pixel at once), a board whose cameras contribute to no pixel, more
// than 63 boards, and a real contribution with gain 0. Deterministic: same input, same bytes.
Result<Partition> partitionLut(const Lut& source, const std::vector<std::vector<int>>& assignment);

// --- The partial-sum record of a border pixel (docs/lut-partition.md, "Partial records") ---
// Per board and border pixel it contributes to, in the row-major order of the source
// panorama, little-endian: the u32 pixel index v * W + u in the source panorama, then
// acc[c] = sum r * weight (u16.16 radiance x u1.14 weight) as 48-bit integers for R, G, B,
// then the u16 sum of the board's real weights (the filler's not included): 24 bytes.
struct PartialRecord {
    std::uint32_t pixel = 0;
    std::array<std::uint64_t, 3> acc{};
    std::uint16_t weight = 0;
};
inline constexpr std::size_t kPartialRecordBytes = 24;
inline constexpr std::uint64_t kPartialAccMax = (std::uint64_t(1) << 48) - 1;
void encodePartial(const PartialRecord& record, std::uint8_t* out);
PartialRecord decodePartial(const std::uint8_t* in);

// Border-band traffic per frame: the partial records every board sends, in bytes.
std::uint64_t borderTrafficBytes(const Partition& partition);

// --- Golden partitioned stitch (non-HDR, non-adaptive, tone mapping off) ---
// A source frame as the stitcher reads it: RGB48 little-endian, `stride` bytes a row.
struct SourceFrame {
    int width = 0, height = 0;
    std::uint32_t stride = 0;
    std::span<const std::uint8_t> bytes;
};
// The stitcher settings this reference models: CTRL.BILINEAR, SOURCE_LEVELS (BLACK, BITS),
// TONEMAP_SCALE; CTRL.TONEMAP_ENABLE, HDR_ENABLE and GAMMA_ENABLE off, BLEND not adaptive.
struct StitchParams {
    bool bilinear = true;
    std::uint32_t black = 0;
    int bits = 12;
    std::uint32_t scale = 65536; // u16.16
};
// Every board stitches its region from its own LUT: the pixels it owns outside the border band
// are final; for the border band it emits partial records (encoded and decoded as on the wire),
// which the concentrator sums and finishes (>> 14, the output code). `frames` are indexed by
// source camera and all of one size (as CAM_SIZE). Returns the panorama as RGB888, row-major.
Result<std::vector<std::uint8_t>> stitchPartitioned(const Partition& partition,
                                                    std::span<const SourceFrame> frames,
                                                    const StitchParams& params);

// --- One board's share of a frame (what a cluster board sends, docs/tile-link.md) ---
// From the board LUT alone: a pixel with a filler word is in the border band (a partial
// record), a covered pixel without one is an interior pixel the board owns (final).
struct BoardLayout {
    std::vector<std::uint32_t> owned;  // source-panorama pixel index v * W + u, row-major in the region
    std::vector<std::uint32_t> border; // the same, of the border pixels it sends a partial record for
};
BoardLayout boardLayout(const Lut& boardLut, const BoardRegion& region, int panoramaWidth);
struct BoardTile {
    std::vector<std::uint8_t> owned;    // RGB888 output codes of BoardLayout::owned, in that order
    std::vector<std::uint8_t> partials; // encoded partial records of BoardLayout::border, in that order
};
// The board's LUT over its region (panorama columns u0.. of a panorama `panoramaWidth` wide) from
// its own cameras' frames (indexed by local camera), with stitchPartitioned's arithmetic.
Result<BoardTile> stitchBoard(const Lut& boardLut, const BoardRegion& region, int panoramaWidth,
                              std::span<const SourceFrame> frames, const StitchParams& params);
// The stitcher's output code of a finished value (acc >> 14), tone mapping and gamma off.
std::uint8_t outputCode(std::uint64_t value, const StitchParams& params);
Status checkStitchParams(const StitchParams& params);

// The CRC32 of a LUT's entries as its file stores them (the header's ENTRIES_CRC; the
// manifest's lut_entries_crc32 of a board).
std::uint32_t entriesCrc32(const Lut& lut);

// --- Files: DIR/board<i>.lut (v1) and DIR/partition.json ---
inline constexpr const char* kManifestName = "partition.json";
std::string boardLutName(std::size_t board);

// Writes the board LUTs and the manifest (JSON text) into `dir` (created if missing).
// What the manifest says of the source beyond the LUT itself:
struct SourceInfo {
    std::string rigName;
    std::string lutFile;      // as an absolute path, for verify without --lut
    std::uint64_t lutBytes = 0; // the source LUT file's size
};
struct PartitionSummary {
    std::string manifest; // the manifest's text
    std::uint64_t boardLutBytes = 0; // all board LUT files together
};
Result<PartitionSummary> writePartition(const Partition& partition, const Lut& source, const SourceInfo& info,
                                        const std::filesystem::path& dir);

// Checks DIR against the source LUT: the manifest's fields, every board LUT's file CRC,
// header and entries (readLutFile), the camera assignment (every camera on one board, ids as
// in the source), calibration hashes, that every pixel is owned by exactly one board (or is
// uncovered), that every contribution of the source is in exactly one board LUT and nothing
// else is, the owned and border counts, and finally that the files are the bytes partitionLut
// writes. The first problem found is the error.
struct PartitionCheck {
    std::size_t boards = 0;
    std::uint64_t pixels = 0, contributions = 0, borderPixels = 0;
    std::string manifest; // the manifest's text
};
Result<PartitionCheck> verifyPartition(const std::filesystem::path& dir, const Lut& source);

} // namespace camhead::lut
