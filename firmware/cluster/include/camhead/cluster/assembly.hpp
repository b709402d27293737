// The partition as the tile link's two ends see it (loaded from a camhead-lut partition
// folder), and the concentrator's per-frame assembly: tiles of one frame number only, the
// border band finished as lut::stitchPartitioned finishes it, a missing cluster's region black
// and its border pixels renormalised over the boards that did send (docs/tile-link.md).
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/cluster/tile_link.hpp"
#include "camhead/lut/partition.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace camhead::cluster {

struct PartitionBoard {
    lut::BoardRegion region;
    std::uint32_t lutEntriesCrc = 0; // the manifest's lut_entries_crc32
    std::size_t cameras = 0;
    lut::BoardLayout layout;         // from its LUT
    std::optional<lut::Lut> lut;     // kept when asked for (the cluster's own)
};

struct PartitionInfo {
    std::filesystem::path dir;
    int width = 0, height = 0;
    std::uint64_t calibrationHash = 0;
    std::uint64_t uncoveredPixels = 0;
    std::vector<PartitionBoard> boards;
    // Bytes board b sends a frame (both messages with their headers).
    std::uint64_t tileBytes(std::size_t b) const;
};

// DIR/partition.json and its board LUTs (each checked against the manifest: its size is its
// region's, its calibration hash the manifest's). keepLut: the board whose LUT is kept in
// memory (-1: none; the concentrator needs the layouts only).
Result<PartitionInfo> loadPartitionInfo(const std::filesystem::path& dir, int keepLut = -1);

// Checks a hello against the partition (board index, hash, its LUT's CRC).
Status checkHello(const PartitionInfo& partition, const Header& header, const Hello& hello);

struct AssemblyStats {
    std::uint64_t assembled = 0;      // panoramas out
    std::uint64_t complete = 0;       // of which every cluster's tiles were in
    std::uint64_t degraded = 0;       // of which some cluster's region was black
    std::uint64_t skipped = 0;        // frames before every cluster had joined (not assembled)
    std::uint64_t lateTiles = 0;      // tiles of a frame already assembled (discarded)
    std::uint64_t rejected = 0;       // messages refused (the connection dropped)
    std::uint64_t losses = 0;         // times a cluster was declared lost
    std::uint64_t returns = 0;        // times a lost cluster came back
    std::uint64_t ended = 0;          // clusters that ended their stream (bye)
    std::uint64_t maxPendingFrames = 0; // frames held at once, at most
    // Assembly latency in frames: how many newer frames some cluster had sent when a frame
    // came out (0: out as soon as its last tile was in), at most and summed.
    std::uint64_t latencyFramesMax = 0, latencyFramesSum = 0;
    std::uint64_t maxTimestampSpreadNs = 0; // of the tiles of one assembled frame
    std::vector<std::uint64_t> lostFrames;  // per board: frames assembled without it
};

// The per-frame assembly. Feed it checked messages of joined boards; it hands out panoramas
// in frame order. A frame is assembled when every cluster that is up has sent both its
// messages, or when some cluster has sent a frame `lateFrames` newer (the missing ones are then
// lost: two frame periods late by default), or when the missing ones' links are down.
class Assembler {
public:
    Assembler(const PartitionInfo& partition, lut::StitchParams params, std::uint64_t lateFrames = 2);

    // A board's link is up with its first frame number (its sync); returns that number.
    std::uint64_t join(std::size_t board);
    // A board's link is down (closed, refused): frames stop waiting for it.
    void leave(std::size_t board);
    // A board ended its stream (its bye): frames stop waiting for it; not a loss.
    void end(std::size_t board);
    // A checked owned or partials message of a joined board; errors are a hostile or broken
    // peer (wrong size, a pixel not its own, a frame far away): the caller drops it.
    Status accept(std::size_t board, const Header& header, std::span<const std::uint8_t> payload);

    // The next panorama if one is ready (RGB888, width x height), with its frame number.
    struct Frame {
        std::uint64_t number = 0;
        std::vector<std::uint8_t> rgb;
        std::vector<std::size_t> missing; // boards whose region is black in it
    };
    std::optional<Frame> next();
    // The next frame now, the clusters it still waits for lost (late in wall time: the
    // concentrator judges it against its frame rate); nothing when nothing of it is in.
    std::optional<Frame> expire();
    // Every frame held, assembled as it is (the end of the run).
    std::optional<Frame> flush();

    // Messages (name, text) for the log since the last call: a loss, a return (each once).
    std::vector<std::pair<std::string, std::string>> takeEvents();
    const AssemblyStats& stats() const { return stats_; }
    std::uint64_t doneThrough() const { return done_; } // the last frame assembled or skipped
    bool up(std::size_t board) const { return boards_[board].up; }
    bool everyoneJoined() const { return allJoined_; }
    std::size_t pendingFrames() const { return pending_.size(); }

private:
    struct Pending {
        std::vector<std::uint8_t> rgb;
        std::vector<std::array<std::uint64_t, 3>> acc; // per border slot
        std::vector<std::uint32_t> weight;
        std::vector<std::uint8_t> got;                 // per board: bit 0 owned, bit 1 partials
        std::uint64_t minTs = ~std::uint64_t(0), maxTs = 0;
    };
    struct BoardState {
        bool joined = false, up = false, lost = false;
        std::uint64_t newest = 0; // newest frame it sent
    };
    Pending& pendingFor(std::uint64_t frame);
    Frame finish(std::uint64_t frame, Pending& p);
    void markLost(const std::vector<std::size_t>& boards, std::uint64_t frame, const std::string& why);

    const PartitionInfo& partition_;
    lut::StitchParams params_;
    std::uint64_t lateFrames_;
    std::vector<std::int32_t> borderSlot_; // per panorama pixel: its border slot, -1 if none
    std::size_t borderSlots_ = 0;
    std::vector<BoardState> boards_;
    std::map<std::uint64_t, Pending> pending_;
    std::uint64_t done_ = 0;      // frames up to this one are assembled or skipped
    std::uint64_t newestAny_ = 0; // newest frame any board sent or was synced to
    bool allJoined_ = false;
    AssemblyStats stats_;
    std::vector<std::pair<std::string, std::string>> events_;
};

} // namespace camhead::cluster
