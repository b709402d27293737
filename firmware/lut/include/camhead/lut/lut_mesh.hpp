// LUT format v2 (mesh): per output tile the candidate cameras and a 4x4 mesh of source positions,
// gains, raw weights and confidences per camera, interpolated in fixed point (lut-format.md, "Format v2").
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/calib/rig.hpp"
#include "camhead/lut/lut.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace camhead::lut {

// The v2 constants of lut-format.md ("Format v2 (mesh)").
struct MeshFormat {
    static constexpr std::uint16_t kVersion = 2;
    static constexpr std::size_t kFixedHeaderBytes = 128;
    static constexpr std::size_t kCameraRecordBytes = 32;
    static constexpr std::size_t kRecordHeaderBytes = 8;  // leaf or split
    static constexpr std::size_t kNodeBytes = 12;
    static constexpr int kNodesPerSlot = 16;              // 4 x 4
    static constexpr int kMaxSlots = 4;
    static constexpr int kPositionFracBits = 10;          // node x, y: s13.10 in 24 bits
    static constexpr int kGainFracBits = 12;              // node gain: u4.12
    static constexpr int kConfidenceFracBits = 15;        // node omega . t: s0.15
    static constexpr int kCoefficientFracBits = 14;       // interpolation coefficients: s1.14
    static constexpr std::int16_t kInvalidConfidence = -32768; // node that does not project
    static constexpr std::int32_t kPositionLimit = (1 << 23) - 1;
    // Source sizes the decoded v1 record can address: its u12.4 positions wrap at 4096 px
    // (buildLut's limit), so a camera is at most 4096 x 4096.
    static constexpr int kMaxSourceSize = 4096;
    // A v2 LUT is one stitcher's: at most the panohead design's max_out_width x max_out_height
    // (design.json; test_lut_format checks the two agree), which bounds what a decode allocates
    // (4096 x 2048 x K x 8 bytes: 256 MiB at K = 4) however small the file.
    static constexpr int kMaxWidth = 4096, kMaxHeight = 2048;
};

// One mesh node as stored (12 bytes): source position, correction gain, raw blending
// weight (only its ratio to the other slots' matters) and omega . t of the node direction.
struct MeshNode {
    std::int32_t x = 0, y = 0;     // s13.10 source pixels (24-bit two's complement in the file)
    std::uint16_t gain = 0;        // u4.12
    std::uint16_t weight = 0;      // raw weight, scaled per leaf
    std::int16_t confidence = MeshFormat::kInvalidConfidence; // s0.15
};

struct MeshCamera {
    std::string id;
    std::uint16_t width = 0, height = 0;
    std::uint32_t pixels = 0;     // output pixels it contributes to (decoded)
    std::int16_t coneLimit = 0;   // cos(fov / 2) in s0.15: a pixel is in the cone above it
};

// A v2 LUT in memory: the header fields and the body (tile directory + records) as stored.
struct MeshLut {
    GridParams grid;
    int k = 1;
    BlendMode blend = BlendMode::gaussian;
    double sigmaD = 0, sigmaR = 0, confidenceThreshold = 0;
    std::uint64_t calibrationHash = 0;
    int tile = 32;    // top-level tile edge in output pixels
    int minTile = 4;  // smallest leaf edge the builder splits to
    std::uint32_t leaves = 0;
    // The builder's proven mesh position error {max, p99, mean} in 1/65536 px (saturated),
    // recorded so that `camhead-lut info` can show it without the rig.
    std::array<std::uint16_t, 3> recordedError{};
    std::vector<MeshCamera> cameras;
    std::vector<std::uint8_t> body; // tilesX * tilesY u32 offsets, then the records

    int tilesX() const { return (grid.width + tile - 1) / tile; }
    int tilesY() const { return (grid.height + tile - 1) / tile; }
};

struct MeshOptions {
    int tile = 32;
    int minTile = 4;
    double positionTolerance = 1.0 / 32; // source pixels, decoded (1/1024 px) against the model
    double gainTolerance = 1.0 / 512;    // half a step of the decoded u2.8 gain
};

// Position error per used contribution: the decoded mesh position (1/1024 px, before the u12.4
// rounding of the v1 record) against the exact projection of the pixel's direction (the camera
// model), and the v1 record's u12.4 position against the same.
struct MeshErrorStats {
    double max = 0, p99 = 0, mean = 0;
};
struct MeshBuildStats {
    std::uint64_t bytes = 0;          // the whole file
    double bytesPerPixel = 0;         // header and mesh included
    std::uint64_t leaves = 0, slots = 0;
    std::array<std::uint64_t, 8> leavesBySize{}; // index log2(edge): 1 .. 32 px (and more)
    MeshErrorStats position;          // mesh position (the datapath's interpolation)
    MeshErrorStats sampled;           // the v1 record's u12.4 position
    std::uint64_t contributions = 0;  // decoded non-empty slots
    std::uint64_t failedPixels = 0;   // leaves at minTile still above a tolerance: their pixels
    std::uint64_t cameraSetDiffers = 0; // pixels whose decoded cameras are not v1's
    std::uint64_t uncoveredPixels = 0;
};

struct MeshBuildResult {
    MeshLut mesh;
    MeshBuildStats stats;
};

// Builds the v2 mesh of `reference` (a v1 LUT built by buildLut from the same rig, grid and
// options: its per-pixel cameras choose each leaf's slots). Every leaf is split until every
// decoded position of every pixel is within positionTolerance of the camera model's exact
// projection (and its gain within gainTolerance), down to minTile, where nodes are pixels.
Result<MeshBuildResult> buildMeshLut(const calib::Rig& rig, const PanoramaGrid& grid,
                                     const BuildOptions& options, const MeshOptions& mesh,
                                     const Lut& reference);

// The datapath: expands one top-level tile (tx, ty) into v1 contribution words, written at
// out[(v * W + u) * K + slot] for the tile's pixels (out has W * H * K words). The exact
// fixed-point arithmetic of lut-format.md. `positions` (optional, same indexing, 2 per word)
// receives the decoded s13.10 mesh positions of the stored contributions.
void expandMeshTile(const MeshLut& mesh, int tx, int ty, std::uint64_t* out,
                    std::int32_t* positions = nullptr);

// The whole v2 LUT expanded into the v1 LUT the stitcher consumes (same header fields).
Lut decodeMeshLut(const MeshLut& mesh);

Result<std::vector<std::uint8_t>> serializeMeshLut(const MeshLut& mesh);
// Verifies the header, both CRCs, the directory and every record (kinds, slot counts,
// cameras, node positions within a sensor size of their camera, unused nodes canonical);
// `source` names the data. Camera pixels are recounted from the decoded records.
Result<MeshLut> parseMeshLut(std::span<const std::uint8_t> bytes, const std::string& source);

// The format version of LUT bytes (0: not a LUT / too short to tell).
int lutFileVersion(std::span<const std::uint8_t> bytes);
// Reads a v1 or a v2 file; a v2 one is decoded into the v1 records it stands for.
Result<Lut> readAnyLutFile(const std::filesystem::path& file);

} // namespace camhead::lut
