// The tile link's concentrator end (firmware/cluster, docs/tile-link.md) fed by hostile
// cluster boards: every message a peer can send goes through decodeHeader, checkPayload and,
// for tiles, the Assembler of a small real partition (the 49-camera hemisphere at 64x32 over
// 7 boards, built and written once), which then assembles, expires and flushes frames; version
// 2's stats and exposure payloads (exposure control across boards) through decodeStats and
// decodeExposure for the board's cameras, and hellos of 24 or 32 bytes (with flags).
//
// Input: records [board u8][40 header bytes][payload length LE16][payload bytes]. With
// board & 0x80 the header is re-encoded from its decoded fields around the payload (right
// magic, header CRC and payload CRC), so the fuzzer reaches the Assembler's own checks;
// board & 0x40 joins, board & 0x20 leaves, board & 0x10 ends the board first.
#include "fuzz_common.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/cluster/assembly.hpp"
#include "camhead/cluster/tile_link.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/lut/partition.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

using namespace camhead;

namespace {

const cluster::PartitionInfo& partition()
{
    static const cluster::PartitionInfo info = [] {
        auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/hemisphere49-vga.json",
                                  calib::RigFormat::camhead);
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, 64, 32));
        if (!rig || !grid)
            std::abort();
        lut::BuildOptions options;
        options.blend = lut::BlendMode::feather;
        options.k = 2;
        options.sigmaR = 0;
        auto built = lut::buildLut(*rig, *grid, options);
        if (!built)
            std::abort();
        auto part = lut::partitionLut(built->lut, lut::contiguousAssignment(49, 7));
        const auto dir = std::filesystem::temp_directory_path() / ("camhead-fuzz-tile-link-" + std::to_string(::getpid()));
        std::filesystem::remove_all(dir);
        if (!part || !lut::writePartition(*part, built->lut, {"hemisphere49-vga", "/nonexistent.lut", 0}, dir))
            std::abort();
        auto loaded = cluster::loadPartitionInfo(dir);
        std::filesystem::remove_all(dir);
        if (!loaded)
            std::abort();
        return std::move(*loaded);
    }();
    return info;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const auto& info = partition();
    cluster::Assembler assembler(info, lut::StitchParams{});
    const std::size_t boards = info.boards.size();
    std::size_t at = 0;
    while (at + 1 + cluster::kHeaderBytes + 2 <= size) {
        const std::uint8_t flags = data[at];
        const std::size_t board = (flags & 0x0f) % boards;
        const std::span<const std::uint8_t, cluster::kHeaderBytes> head(data + at + 1, cluster::kHeaderBytes);
        at += 1 + cluster::kHeaderBytes;
        const std::size_t length = std::min<std::size_t>(data[at] | std::size_t(data[at + 1]) << 8, size - at - 2);
        at += 2;
        std::span<const std::uint8_t> payload(data + at, length);
        at += length;
        if (flags & 0x40)
            (void)assembler.join(board);
        if (flags & 0x20)
            assembler.leave(board);
        if (flags & 0x10)
            assembler.end(board);
        auto header = cluster::decodeHeader(head);
        std::vector<std::uint8_t> framed;
        if (flags & 0x80) {
            // The fields as decoded (or as read raw when the header check failed), re-framed.
            cluster::Header h = header ? *header : cluster::Header{};
            if (!header) {
                h.kind = cluster::Kind(std::uint16_t(head[6] | head[7] << 8) % 9);
                h.board = std::uint16_t(head[8] | head[9] << 8);
                h.frame = head[12];
            }
            h.payloadBytes = std::uint32_t(payload.size());
            framed = cluster::encodeMessage(h, payload);
            header = cluster::decodeHeader(std::span<const std::uint8_t, cluster::kHeaderBytes>(framed.data(), cluster::kHeaderBytes));
            payload = std::span<const std::uint8_t>(framed).subspan(cluster::kHeaderBytes);
        }
        if (!header)
            continue;
        if (!cluster::checkPayload(*header, payload))
            continue;
        if (header->kind == cluster::Kind::hello &&
            (payload.size() == cluster::kHelloBytes || payload.size() == cluster::kHelloFlagsBytes))
            (void)cluster::checkHello(info, *header, cluster::decodeHello(payload));
        // Version 2's exposure control across boards: both payloads decoded as either end would.
        if (header->kind == cluster::Kind::stats)
            (void)cluster::decodeStats(payload, info.boards[board].cameras);
        if (header->kind == cluster::Kind::exposure)
            (void)cluster::decodeExposure(payload, info.boards[board].cameras);
        if (header->kind == cluster::Kind::owned || header->kind == cluster::Kind::partials)
            (void)assembler.accept(board, *header, payload);
        while (assembler.next()) {
        }
        (void)assembler.takeEvents();
    }
    (void)assembler.expire();
    while (assembler.flush()) {
    }
    return 0;
}
