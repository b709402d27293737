// The partition folder as the tile link reads it, and the concentrator's per-frame assembly.
#include "camhead/cluster/assembly.hpp"

#include "camhead/base/json.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/lut/lut_file.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>

namespace camhead::cluster {

namespace {

constexpr std::uint64_t kFarFrames = 64; // a frame this far before the assembly point is refused

std::uint64_t hexValue(const nlohmann::json& j)
{
    return j.is_string() ? std::strtoull(j.get<std::string>().c_str(), nullptr, 16) : 0;
}

} // namespace

std::uint64_t PartitionInfo::tileBytes(std::size_t b) const
{
    return tileBytesPerFrame(boards[b].layout.owned.size(), boards[b].layout.border.size());
}

Result<PartitionInfo> loadPartitionInfo(const std::filesystem::path& dir, int keepLut)
{
    const auto manifestFile = dir / lut::kManifestName;
    auto text = readTextFileLimited(manifestFile.string());
    if (!text)
        return fail(Error(text.error()).context("partition: "));
    PartitionInfo info;
    info.dir = dir;
    try {
        auto parsed = parseJsonDocument(*text, manifestFile.string());
        if (!parsed)
            return fail(parsed.error());
        const auto& m = *parsed;
        if (m.value("format", "") != "camhead-lut-partition" || m.value("version", 0) != 1)
            return fail(Errc::invalid_argument, manifestFile.string() + ": not a camhead-lut partition manifest v1");
        info.width = m.at("source").at("width").get<int>();
        info.height = m.at("source").at("height").get<int>();
        info.calibrationHash = hexValue(m.at("calibration_hash"));
        info.uncoveredPixels = m.value("uncovered_pixels", std::uint64_t(0));
        const auto& boards = m.at("board");
        if (!boards.is_array() || boards.empty() || boards.size() > 63)
            return fail(Errc::invalid_argument, manifestFile.string() + ": $.board: 1..63 boards expected");
        for (std::size_t b = 0; b < boards.size(); ++b) {
            const auto& jb = boards[b];
            PartitionBoard board;
            const auto& r = jb.at("region");
            board.region = {r.at("u0").get<int>(), r.at("v0").get<int>(), r.at("width").get<int>(),
                            r.at("height").get<int>()};
            board.lutEntriesCrc = static_cast<std::uint32_t>(hexValue(jb.at("lut_entries_crc32")));
            board.cameras = jb.at("cameras").size();
            const auto lutFile = dir / jb.at("lut").get<std::string>();
            auto lut = lut::readLutFile(lutFile);
            if (!lut)
                return fail(Error(lut.error()).context("partition board " + std::to_string(b) + ": "));
            if (lut->grid.width != board.region.width || lut->grid.height != board.region.height ||
                board.region.u0 < 0 || board.region.v0 < 0 || board.region.u0 + board.region.width > info.width ||
                board.region.v0 + board.region.height > info.height)
                return fail(Errc::invalid_argument, lutFile.string() + ": its " + std::to_string(lut->grid.width) +
                                                        "x" + std::to_string(lut->grid.height) +
                                                        " grid is not the manifest's region in the panorama");
            if (lut->calibrationHash != info.calibrationHash)
                return fail(Errc::invalid_argument, lutFile.string() + ": calibration hash is not the manifest's");
            // The hello's CRC is checked against this: the file's entries, not only the manifest.
            if (const auto crc = lut::entriesCrc32(*lut); crc != board.lutEntriesCrc)
                return fail(Errc::mismatch, lutFile.string() + ": its entries' CRC32 " + hex(crc, 8) +
                                                " is not the manifest's " + hex(board.lutEntriesCrc, 8) +
                                                " (the file was changed after camhead-lut partition)");
            if (lut->cameras.size() != board.cameras)
                return fail(Errc::invalid_argument, lutFile.string() + ": " + std::to_string(lut->cameras.size()) +
                                                        " cameras, the manifest lists " + std::to_string(board.cameras));
            board.layout = lut::boardLayout(*lut, board.region, info.width);
            if (int(b) == keepLut)
                board.lut = std::move(*lut);
            info.boards.push_back(std::move(board));
        }
    } catch (const std::exception& e) {
        return fail(Errc::invalid_argument, manifestFile.string() + ": " + e.what());
    }
    return info;
}

Status checkHello(const PartitionInfo& partition, const Header& header, const Hello& hello)
{
    if (header.boards != partition.boards.size())
        return fail(Errc::invalid_argument, "hello: a partition of " + std::to_string(header.boards) +
                                                " boards, the concentrator's has " +
                                                std::to_string(partition.boards.size()));
    if (header.board >= partition.boards.size())
        return fail(Errc::invalid_argument, "hello: board " + std::to_string(header.board) +
                                                " is not in the partition (0.." +
                                                std::to_string(partition.boards.size() - 1) + ")");
    if (hello.calibrationHash != partition.calibrationHash)
        return fail(Errc::invalid_argument, "hello: board " + std::to_string(header.board) +
                                                " runs another calibration (hash " + hex(hello.calibrationHash, 16) +
                                                ", the partition's " + hex(partition.calibrationHash, 16) + ")");
    if (hello.lutEntriesCrc != partition.boards[header.board].lutEntriesCrc)
        return fail(Errc::invalid_argument, "hello: board " + std::to_string(header.board) +
                                                " runs another LUT (entries CRC " + hex(hello.lutEntriesCrc, 8) +
                                                ", the partition's " +
                                                hex(partition.boards[header.board].lutEntriesCrc, 8) + ")");
    if (hello.framePeriodNs == 0)
        return fail(Errc::invalid_argument, "hello: board " + std::to_string(header.board) + " has no frame period");
    return ok();
}

Assembler::Assembler(const PartitionInfo& partition, lut::StitchParams params, std::uint64_t lateFrames)
    : partition_(partition), params_(params), lateFrames_(std::max<std::uint64_t>(lateFrames, 1)),
      borderSlot_(std::size_t(partition.width) * std::size_t(partition.height), -1), boards_(partition.boards.size())
{
    for (const auto& board : partition.boards)
        for (const auto p : board.layout.border)
            if (borderSlot_[p] < 0)
                borderSlot_[p] = std::int32_t(borderSlots_++);
    stats_.lostFrames.assign(partition.boards.size(), 0);
}

std::uint64_t Assembler::join(std::size_t board)
{
    auto& b = boards_[board];
    const std::uint64_t first = std::max(newestAny_, done_) + 1;
    b.up = true;
    b.joined = true;
    newestAny_ = std::max(newestAny_, first - 1);
    if (b.lost) {
        b.lost = false;
        ++stats_.returns;
        events_.emplace_back("cluster_back", "cluster " + std::to_string(board) + " is back from frame " +
                                                 std::to_string(first));
    }
    if (!allJoined_ && std::all_of(boards_.begin(), boards_.end(), [](const BoardState& s) { return s.joined; })) {
        allJoined_ = true;
        stats_.skipped += first - 1 - done_;
        done_ = first - 1;
        pending_.erase(pending_.begin(), pending_.lower_bound(first));
    }
    return first;
}

void Assembler::leave(std::size_t board)
{
    auto& b = boards_[board];
    b.up = false;
    if (!allJoined_) {
        b.joined = false; // the start waits for it again
        return;
    }
    if (!b.lost) {
        b.lost = true;
        ++stats_.losses;
        events_.emplace_back("cluster_lost", "cluster " + std::to_string(board) + " link down before frame " +
                                                 std::to_string(done_ + 1) + ": its region is black until it returns");
    }
}

void Assembler::end(std::size_t board)
{
    auto& b = boards_[board];
    b.up = false;
    if (!allJoined_)
        b.joined = false;
    ++stats_.ended;
}

Assembler::Pending& Assembler::pendingFor(std::uint64_t frame)
{
    auto it = pending_.find(frame);
    if (it != pending_.end())
        return it->second;
    Pending p;
    p.rgb.assign(std::size_t(partition_.width) * std::size_t(partition_.height) * 3, 0);
    p.acc.assign(borderSlots_, {});
    p.weight.assign(borderSlots_, 0);
    p.got.assign(boards_.size(), 0);
    auto& made = pending_.emplace(frame, std::move(p)).first->second;
    stats_.maxPendingFrames = std::max<std::uint64_t>(stats_.maxPendingFrames, pending_.size());
    return made;
}

Status Assembler::accept(std::size_t board, const Header& header, std::span<const std::uint8_t> payload)
{
    const auto& layout = partition_.boards[board].layout;
    const std::string who = "cluster " + std::to_string(board) + " frame " + std::to_string(header.frame) + ": ";
    if (header.kind != Kind::owned && header.kind != Kind::partials)
        return fail(Errc::invalid_argument, who + "a " + kindName(header.kind) + " message is not a tile");
    if (header.frame + kFarFrames < done_ || header.frame == 0)
        return fail(Errc::invalid_argument, who + "far in the past (the concentrator is at frame " +
                                                std::to_string(done_ + 1) + ")");
    // Ahead of the assembly point by more than the credit allows (lateFrames past the last
    // ack, twice that for a cluster that came back while others ran ahead): anchored to the
    // assembly point, not to the newest frame, so a peer cannot ratchet the window forward.
    if (header.frame > done_ + 2 * lateFrames_ + 1)
        return fail(Errc::invalid_argument, who + "beyond its credit (the concentrator is at frame " +
                                                std::to_string(done_ + 1) + ", credit " +
                                                std::to_string(lateFrames_) + " frames)");
    const bool owned = header.kind == Kind::owned;
    const std::size_t want = owned ? layout.owned.size() * 3 : layout.border.size() * lut::kPartialRecordBytes;
    if (payload.size() != want)
        return fail(Errc::invalid_argument, who + kindName(header.kind) + " payload of " +
                                                std::to_string(payload.size()) + " bytes, its tile has " +
                                                std::to_string(want));
    std::vector<lut::PartialRecord> records;
    if (!owned) {
        records.reserve(layout.border.size());
        for (std::size_t i = 0; i < layout.border.size(); ++i) {
            const auto r = lut::decodePartial(payload.data() + i * lut::kPartialRecordBytes);
            if (r.pixel != layout.border[i])
                return fail(Errc::invalid_argument, who + "partial record " + std::to_string(i) + " is for pixel " +
                                                        std::to_string(r.pixel) + ", not its border pixel " +
                                                        std::to_string(layout.border[i]));
            if (r.weight > lut::Contribution::kWeightOne)
                return fail(Errc::invalid_argument, who + "partial record " + std::to_string(i) + " has weight " +
                                                        std::to_string(r.weight) + " > 16384");
            records.push_back(r);
        }
    }
    auto& b = boards_[board];
    b.newest = std::max(b.newest, header.frame);
    newestAny_ = std::max(newestAny_, header.frame);
    if (header.frame <= done_) {
        ++stats_.lateTiles;
        return ok();
    }
    if (b.lost && b.up) {
        b.lost = false;
        ++stats_.returns;
        events_.emplace_back("cluster_back", "cluster " + std::to_string(board) + " is back at frame " +
                                                 std::to_string(header.frame));
    }
    auto& p = pendingFor(header.frame);
    const std::uint8_t bit = owned ? 1 : 2;
    if (p.got[board] & bit)
        return fail(Errc::invalid_argument, who + kindName(header.kind) + " sent twice");
    p.got[board] |= bit;
    p.minTs = std::min(p.minTs, header.timestampNs);
    p.maxTs = std::max(p.maxTs, header.timestampNs);
    if (owned) {
        for (std::size_t i = 0; i < layout.owned.size(); ++i)
            std::copy_n(payload.data() + 3 * i, 3, p.rgb.data() + std::size_t(layout.owned[i]) * 3);
    } else {
        for (const auto& r : records) {
            const auto slot = std::size_t(borderSlot_[r.pixel]);
            for (std::size_t ch = 0; ch < 3; ++ch)
                p.acc[slot][ch] += r.acc[ch];
            p.weight[slot] += r.weight;
        }
    }
    return ok();
}

Assembler::Frame Assembler::finish(std::uint64_t frame, Pending& p)
{
    Frame out;
    out.number = frame;
    for (std::size_t b = 0; b < boards_.size(); ++b)
        if (p.got[b] != 3) {
            out.missing.push_back(b);
            ++stats_.lostFrames[b];
        }
    // The border band: every pixel finished from the sums that arrived. With every board in,
    // the weights sum to 16384 and acc / 16384 is stitchPartitioned's acc >> 14; without one,
    // the pixel is renormalised over the boards that sent (black when none did).
    for (std::size_t b = 0; b < partition_.boards.size(); ++b)
        for (const auto pixel : partition_.boards[b].layout.border) {
            const auto slot = std::size_t(borderSlot_[pixel]);
            const std::uint32_t w = p.weight[slot];
            for (std::size_t ch = 0; ch < 3; ++ch)
                p.rgb[std::size_t(pixel) * 3 + ch] = w == 0 ? 0 : lut::outputCode(p.acc[slot][ch] / w, params_);
        }
    out.rgb = std::move(p.rgb);
    ++stats_.assembled;
    ++(out.missing.empty() ? stats_.complete : stats_.degraded);
    if (p.maxTs >= p.minTs)
        stats_.maxTimestampSpreadNs = std::max(stats_.maxTimestampSpreadNs, p.maxTs - p.minTs);
    const std::uint64_t latency = newestAny_ > frame ? newestAny_ - frame : 0;
    stats_.latencyFramesMax = std::max(stats_.latencyFramesMax, latency);
    stats_.latencyFramesSum += latency;
    done_ = frame;
    return out;
}

std::optional<Assembler::Frame> Assembler::next()
{
    if (!allJoined_)
        return std::nullopt;
    const std::uint64_t f = done_ + 1;
    auto it = pending_.find(f);
    std::vector<std::size_t> waiting;
    for (std::size_t b = 0; b < boards_.size(); ++b)
        if (boards_[b].up && !boards_[b].lost && (it == pending_.end() || it->second.got[b] != 3))
            waiting.push_back(b);
    if (it == pending_.end() && waiting.empty())
        return std::nullopt; // nothing of it yet and nobody to wait for
    if (!waiting.empty()) {
        if (newestAny_ < f + lateFrames_)
            return std::nullopt;
        markLost(waiting, f, std::to_string(lateFrames_) + " frames late");
    }
    Pending p = it == pending_.end() ? Pending{} : std::move(it->second);
    if (it != pending_.end())
        pending_.erase(it);
    else {
        p.rgb.assign(std::size_t(partition_.width) * std::size_t(partition_.height) * 3, 0);
        p.acc.assign(borderSlots_, {});
        p.weight.assign(borderSlots_, 0);
        p.got.assign(boards_.size(), 0);
    }
    return finish(f, p);
}

void Assembler::markLost(const std::vector<std::size_t>& boards, std::uint64_t frame, const std::string& why)
{
    for (const auto b : boards) {
        boards_[b].lost = true;
        ++stats_.losses;
        events_.emplace_back("cluster_lost", "cluster " + std::to_string(b) + " is " + why + " at frame " +
                                                 std::to_string(frame) + ": its region is black until it returns");
    }
}

std::optional<Assembler::Frame> Assembler::expire()
{
    if (auto f = next())
        return f;
    const std::uint64_t f = done_ + 1;
    auto it = pending_.find(f);
    if (!allJoined_ || it == pending_.end())
        return std::nullopt;
    std::vector<std::size_t> waiting;
    for (std::size_t b = 0; b < boards_.size(); ++b)
        if (boards_[b].up && !boards_[b].lost && it->second.got[b] != 3)
            waiting.push_back(b);
    markLost(waiting, f, "late");
    Pending p = std::move(it->second);
    pending_.erase(it);
    return finish(f, p);
}

std::optional<Assembler::Frame> Assembler::flush()
{
    if (auto f = next())
        return f;
    if (pending_.empty())
        return std::nullopt;
    auto it = pending_.begin();
    const std::uint64_t f = it->first;
    Pending p = std::move(it->second);
    pending_.erase(it);
    return finish(f, p);
}

std::vector<std::pair<std::string, std::string>> Assembler::takeEvents() { return std::exchange(events_, {}); }

} // namespace camhead::cluster
