// The DDR budget of a board and mode: what every DMA master of the PL design moves per
// frame and per second (sensor writes, LUT and source reads of the stitcher, its
// framebuffer writes, scan-out), against the board's DDR; and the DMA memory the mode
// occupies (frame rings, LUTs, framebuffers), from which each board's u-dma-buf pool is
// sized. The sizes are the ones the firmware allocates (receiver stride, LUT file size,
// framebuffer stride), not estimates of them.
#pragma once

#include "camhead/board/board.hpp"
#include "camhead/board/ddr.hpp"
#include "camhead/calib/rig.hpp"
#include "camhead/base/result.hpp"
#include "camhead/regs/regmap.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace camhead::budget {

struct Mode {
    int width = 2048; // panorama, pixels
    int height = 1024;
    int k = 2;         // contributions per output pixel in the LUT
    double fps = 0;    // frames per second; 0: the sensors' frame rate
    // The display the scan-out feeds (its framebuffer reads); 0 x 0: no display.
    int displayWidth = 1920;
    int displayHeight = 1080;
    double displayHz = 60;
    // Stitcher source reads per source byte: 1 if every pixel of every camera were read
    // exactly once. The source cache's design target is 1.5 (issue #18); the RTL
    // stitcher's measured figure replaces it when it exists.
    double sourceReadFactor = 1.5;
    // Fraction of the DDR's peak the PL's masters can use together: refresh, read/write
    // turnarounds, bank conflicts and the CPU's share. 0.7 is a common planning figure
    // for the Zynq PS DDR controllers with several streaming masters; a board measurement
    // replaces it.
    double ddrEfficiency = 0.7;
    // Bytes per pixel the receivers store in their rings; 0: what this design's receivers
    // write (RGB48, 6 B/px). 2 asks what RAW16 rings (Bayer words, the demosaic moved into
    // the stitcher's source fetch) would need: a what-if, not something the IP can do today.
    int ringBytesPerPixel = 0;
    std::string ddr; // a DdrPreset name; empty: the board's memory.ddr
    // The LUT the stitcher reads: 0 bytes, format v1 at K (8 B per contribution, what the
    // stitcher streams today); otherwise a LUT file's size and format (camhead-diag budget
    // --lut FILE). A v2 (mesh) file is a what-if: the firmware decodes it into v1 records
    // on the CPU, so today's stitcher still reads and holds the v1 size.
    std::uint64_t lutFileBytes = 0;
    int lutFormat = 1;

    // The mode names a design that does not exist yet: the LUT of a format the stitcher does
    // not read, or rings of another pixel size.
    bool lutWhatIf() const { return lutFileBytes && lutFormat != 1; }
    bool whatIf() const { return ringBytesPerPixel || lutWhatIf(); }
};

struct Traffic {
    std::string name;   // "sensor writes"
    std::string detail; // how it is counted
    double bytesPerFrame = 0;
    double bytesPerSecond = 0;
};

struct Region {
    std::string name; // "frame rings"
    std::uint64_t count = 0;
    std::uint64_t bytes = 0; // each
    std::uint64_t total() const { return count * bytes; }
};

struct Report {
    std::string board;
    int cameras = 0;
    int sensorWidth = 0, sensorHeight = 0; // the largest camera of the rig
    double fps = 0;
    Mode mode;
    std::vector<Traffic> traffic;
    double totalBytesPerSecond = 0;
    double lutBytesPerOutputPixel = 0; // header included, of the LUT the mode names
    double lutV1BytesPerOutputPixel = 0; // the same panorama and K in format v1
    double ddrBytesPerOutputPixel = 0; // every master's bytes per frame over W x H
    const board::DdrPreset* ddr = nullptr; // null: the board names none and --ddr was not given
    double usableBytesPerSecond = 0;       // peak x efficiency
    double utilisation = 0;                // total / usable
    bool fits = true;                      // utilisation <= 1 (true without a DDR)
    double maxFps = 0;                     // frames per second that fit (0 without a DDR)
    std::vector<Region> memory;            // each region rounded up to 4 KiB pages
    std::uint64_t poolBytes = 0;           // sum, rounded up to 1 MiB: the u-dma-buf pool
};

// Frame rate of a sensor part in its default mode, if the part's timing is known.
std::optional<double> sensorFrameRate(const std::string& part);

// Errors (invalid_argument): a mode outside the design's limits (size, K), an unknown DDR,
// a rate that cannot be found (a part without known timing and no fps), non-positive figures.
Result<Report> compute(const board::Board& board, const calib::Rig& rig, const regs::Design& design,
                       const Mode& mode);

// "budget: zed-ring8 at 2048x1024 K=2, 30.0 fps needs 8.54 GB/s of ddr3-1066-x32's usable
// 2.99 GB/s (286 %); fits up to 10.5 fps": one line for a log.
std::string summary(const Report& report);

constexpr std::uint64_t kPageBytes = 4096;
constexpr std::uint64_t kPoolAlignment = 1u << 20;

} // namespace camhead::budget
