// Partitioned LUTs: split by camera ownership, border band, manifest, verification, golden stitch.
#include "camhead/lut/partition.hpp"

#include "camhead/base/crc32.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/base/json.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <map>
#include <optional>

namespace camhead::lut {

namespace {

namespace ent = lutfmt::entry;
using nlohmann::json;

constexpr int kManifestVersion = 1;
constexpr const char* kManifestFormat = "camhead-lut-partition";

std::string pixelName(std::size_t pixel, int width)
{
    return "pixel (" + std::to_string(pixel % std::size_t(width)) + ", " +
           std::to_string(pixel / std::size_t(width)) + ")";
}

std::uint64_t withCamera(std::uint64_t word, unsigned camera)
{
    return (word & ~ent::CAMERA::mask) | ent::CAMERA::make(camera);
}

std::uint64_t fillerWord(std::uint32_t weight)
{
    Contribution c;
    c.camera = 0;
    c.weight = static_cast<std::uint16_t>(weight);
    c.gain = 0;
    return c.pack();
}

// The CRC32 of a LUT's entries as the file stores them (the header's ENTRIES_CRC).
std::uint32_t entriesCrc(const Lut& lut)
{
    std::array<std::uint8_t, 8 * 4096> chunk{};
    std::uint32_t crc = 0;
    for (std::size_t i = 0; i < lut.entries.size(); i += 4096) {
        const std::size_t n = std::min<std::size_t>(4096, lut.entries.size() - i);
        for (std::size_t j = 0; j < n; ++j)
            lutfmt::storeLe(chunk.data() + 8 * j, lut.entries[i + j]);
        crc = crc32(std::span<const std::uint8_t>(chunk.data(), 8 * n), crc);
    }
    return crc;
}

} // namespace

std::uint32_t entriesCrc32(const Lut& lut) { return entriesCrc(lut); }

bool isFiller(const Contribution& c)
{
    return !c.empty() && c.gain == 0 && c.camera == 0 && c.x == 0 && c.y == 0;
}

std::vector<std::vector<int>> contiguousAssignment(int cameraCount, int boards)
{
    std::vector<std::vector<int>> groups(std::size_t(std::max(boards, 0)));
    for (int b = 0; b < boards; ++b)
        for (int c = b * cameraCount / boards; c < (b + 1) * cameraCount / boards; ++c)
            groups[std::size_t(b)].push_back(c);
    return groups;
}

Result<Partition> partitionLut(const Lut& source, const std::vector<std::vector<int>>& assignment)
{
    const int cameraCount = int(source.cameras.size());
    if (assignment.empty() || assignment.size() > LutFormat::kMaxCameras)
        return fail(Errc::invalid_argument, "partition: " + std::to_string(assignment.size()) +
                                                " boards is not 1..63");
    if (source.entries.size() != source.pixelCount() * std::size_t(source.k))
        return fail(Errc::invalid_argument, "partition: the source LUT's entry count is not W x H x K");
    std::vector<int> boardOf(std::size_t(cameraCount), -1);
    for (std::size_t b = 0; b < assignment.size(); ++b) {
        if (assignment[b].empty())
            return fail(Errc::invalid_argument, "partition: board " + std::to_string(b) + " has no cameras");
        for (int c : assignment[b]) {
            if (c < 0 || c >= cameraCount)
                return fail(Errc::invalid_argument, "partition: board " + std::to_string(b) + ": camera " +
                                                        std::to_string(c) + " is not one of the LUT's " +
                                                        std::to_string(cameraCount) + " cameras");
            if (boardOf[std::size_t(c)] >= 0)
                return fail(Errc::invalid_argument,
                            "partition: camera " + std::to_string(c) + " (" + source.cameras[std::size_t(c)].id +
                                (boardOf[std::size_t(c)] == int(b)
                                     ? ") is listed twice for board " + std::to_string(b)
                                     : ") is on boards " + std::to_string(boardOf[std::size_t(c)]) + " and " +
                                           std::to_string(b)));
            boardOf[std::size_t(c)] = int(b);
        }
    }
    for (int c = 0; c < cameraCount; ++c)
        if (boardOf[std::size_t(c)] < 0)
            return fail(Errc::invalid_argument, "partition: camera " + std::to_string(c) + " (" +
                                                    source.cameras[std::size_t(c)].id + ") is on no board");
    const std::size_t k = std::size_t(source.k);
    const bool adaptive = source.blend == BlendMode::gaussian && source.sigmaR > 0;
    Partition part;
    part.grid = source.grid;
    part.k = source.k;
    part.calibrationHash = source.calibrationHash;
    part.owner.assign(source.pixelCount(), -1);
    part.boardsAt.assign(source.pixelCount(), 0);
    part.boards.resize(assignment.size());
    struct Box {
        int u0 = INT32_MAX, v0 = INT32_MAX, u1 = -1, v1 = -1;
    };
    std::vector<Box> boxes(assignment.size());
    const int width = source.grid.width;
    for (std::size_t p = 0; p < source.pixelCount(); ++p) {
        std::uint64_t mask = 0;
        for (std::size_t s = 0; s < k; ++s) {
            const auto c = Contribution::unpack(source.entries[p * k + s]);
            if (c.empty())
                continue;
            if (adaptive && c.rangeTerm)
                return fail(Errc::unsupported,
                            "partition: the LUT is adaptive Gaussian (sigma_r " + std::to_string(source.sigmaR) +
                                " with range bits, first at " + pixelName(p, width) +
                                "): the range term needs every contribution of a pixel on one board; "
                                "rebuild it with --sigma-r 0");
            if (c.gain == 0)
                return fail(Errc::unsupported, "partition: " + pixelName(p, width) + " slot " + std::to_string(s) +
                                                   " has vignetting gain 0, which a board LUT uses as its filler");
            if (c.camera >= cameraCount)
                return fail(Errc::invalid_argument, "partition: " + pixelName(p, width) +
                                                        " names camera " + std::to_string(c.camera));
            const int b = boardOf[c.camera];
            if (part.owner[p] < 0)
                part.owner[p] = static_cast<std::int8_t>(b); // the first (strongest) contribution's board
            mask |= std::uint64_t(1) << b;
        }
        part.boardsAt[p] = static_cast<std::uint8_t>(std::popcount(mask));
        if (part.owner[p] < 0)
            ++part.uncoveredPixels;
        else
            ++part.boards[std::size_t(part.owner[p])].ownedPixels;
        if (part.boardsAt[p] >= 2)
            ++part.borderPixels;
        const int u = int(p % std::size_t(width)), v = int(p / std::size_t(width));
        for (std::size_t b = 0; b < assignment.size(); ++b) {
            if (!(mask >> b & 1))
                continue;
            auto& box = boxes[b];
            box.u0 = std::min(box.u0, u);
            box.v0 = std::min(box.v0, v);
            box.u1 = std::max(box.u1, u);
            box.v1 = std::max(box.v1, v);
            if (part.boardsAt[p] >= 2)
                ++part.boards[b].borderPixels;
        }
    }
    auto grid = PanoramaGrid::create(source.grid);
    if (!grid)
        return fail(grid.error());
    const std::uint64_t empty = Contribution{}.pack();
    for (std::size_t b = 0; b < assignment.size(); ++b) {
        auto& board = part.boards[b];
        const auto& box = boxes[b];
        if (box.u1 < 0)
            return fail(Errc::invalid_argument, "partition: the cameras of board " + std::to_string(b) +
                                                    " contribute to no output pixel");
        board.cameras = assignment[b];
        std::vector<int> localOf(std::size_t(cameraCount), -1);
        for (std::size_t i = 0; i < board.cameras.size(); ++i)
            localOf[std::size_t(board.cameras[i])] = int(i);
        // The compact region (its bounding box); a rectilinear view cannot be cut (its grid
        // has no sub-window form), so there a board takes the whole view.
        if (grid->separable())
            board.region = {box.u0, box.v0, box.u1 - box.u0 + 1, box.v1 - box.v0 + 1};
        else
            board.region = {0, 0, source.grid.width, source.grid.height};
        auto& lut = board.lut;
        if (grid->separable()) {
            auto sub = grid->refined(board.region.u0, board.region.v0, board.region.u0 + board.region.width,
                                     board.region.v0 + board.region.height, board.region.width,
                                     board.region.height);
            if (!sub)
                return fail(sub.error());
            lut.grid = sub->params();
        } else {
            lut.grid = source.grid;
        }
        lut.k = source.k;
        lut.blend = source.blend;
        lut.sigmaD = source.sigmaD;
        lut.sigmaR = source.sigmaR;
        lut.confidenceThreshold = source.confidenceThreshold;
        lut.calibrationHash = source.calibrationHash;
        for (int c : board.cameras) {
            LutCamera camera = source.cameras[std::size_t(c)];
            camera.pixels = 0;
            lut.cameras.push_back(camera);
        }
        lut.entries.resize(lut.pixelCount() * k);
        std::size_t out = 0;
        for (int v = board.region.v0; v < board.region.v0 + board.region.height; ++v)
            for (int u = board.region.u0; u < board.region.u0 + board.region.width; ++u) {
                const std::size_t p = std::size_t(v) * std::size_t(width) + std::size_t(u);
                const std::size_t first = out;
                std::uint32_t weight = 0;
                if (part.boardsAt[p] == 1 && part.owner[p] == int(b)) { // all of it: the source's words
                    for (std::size_t s = 0; s < k; ++s) {
                        const auto word = source.entries[p * k + s];
                        const auto c = Contribution::unpack(word);
                        lut.entries[out++] = c.empty() ? word : withCamera(word, unsigned(localOf[c.camera]));
                    }
                } else {
                    for (std::size_t s = 0; s < k; ++s) {
                        const auto word = source.entries[p * k + s];
                        const auto c = Contribution::unpack(word);
                        if (c.empty() || localOf[c.camera] < 0)
                            continue;
                        lut.entries[out++] = withCamera(word, unsigned(localOf[c.camera]));
                        weight += c.weight;
                    }
                    if (out > first) // a border pixel: close its weights with the filler
                        lut.entries[out++] = fillerWord(Contribution::kWeightOne - weight);
                    while (out < first + k)
                        lut.entries[out++] = empty;
                }
                for (std::size_t s = first; s < first + k; ++s) {
                    const auto c = Contribution::unpack(lut.entries[s]);
                    if (!c.empty() && !isFiller(c) && c.weight > 0)
                        ++lut.cameras[c.camera].pixels;
                }
            }
    }
    return part;
}

void encodePartial(const PartialRecord& record, std::uint8_t* out)
{
    lutfmt::storeLe(out, record.pixel);
    for (std::size_t ch = 0; ch < 3; ++ch)
        for (int i = 0; i < 6; ++i)
            out[4 + ch * 6 + std::size_t(i)] = static_cast<std::uint8_t>(record.acc[ch] >> (8 * i));
    lutfmt::storeLe(out + 22, record.weight);
}

PartialRecord decodePartial(const std::uint8_t* in)
{
    PartialRecord record;
    record.pixel = lutfmt::loadLe<std::uint32_t>(in);
    for (std::size_t ch = 0; ch < 3; ++ch)
        for (int i = 0; i < 6; ++i)
            record.acc[ch] |= std::uint64_t(in[4 + ch * 6 + std::size_t(i)]) << (8 * i);
    record.weight = lutfmt::loadLe<std::uint16_t>(in + 22);
    return record;
}

std::uint64_t borderTrafficBytes(const Partition& partition)
{
    std::uint64_t records = 0;
    for (const auto& board : partition.boards)
        records += board.borderPixels;
    return records * kPartialRecordBytes;
}

Status checkStitchParams(const StitchParams& params)
{
    if (params.bits < 1 || params.bits > 16 || std::int64_t(params.black) >= (std::int64_t(1) << params.bits) - 1)
        return fail(Errc::invalid_argument, "stitch: source levels " + std::to_string(params.bits) +
                                                " bits, black " + std::to_string(params.black) + " are invalid");
    return ok();
}

std::uint8_t outputCode(std::uint64_t value, const StitchParams& params)
{
    // The stitcher's output code with tone mapping and gamma off (StitcherModel's toCode).
    value = std::min<std::uint64_t>(value * params.scale >> 16, std::uint64_t(1) << 40);
    const std::uint64_t t = std::min<std::uint64_t>(value, 65535);
    return static_cast<std::uint8_t>((t * 255 + 32767) / 65535);
}

BoardLayout boardLayout(const Lut& boardLut, const BoardRegion& region, int panoramaWidth)
{
    BoardLayout layout;
    const std::size_t k = std::size_t(boardLut.k);
    for (int v = 0; v < region.height; ++v)
        for (int u = 0; u < region.width; ++u) {
            bool any = false, filler = false;
            for (std::size_t slot = 0; slot < k; ++slot) {
                const auto c = boardLut.at(u, v, int(slot));
                any = any || !c.empty();
                filler = filler || (!c.empty() && isFiller(c));
            }
            const auto p = static_cast<std::uint32_t>(std::size_t(v + region.v0) * std::size_t(panoramaWidth) +
                                                      std::size_t(u + region.u0));
            if (filler)
                layout.border.push_back(p);
            else if (any)
                layout.owned.push_back(p);
        }
    return layout;
}

Result<BoardTile> stitchBoard(const Lut& boardLut, const BoardRegion& region, int panoramaWidth,
                              std::span<const SourceFrame> frames, const StitchParams& params)
{
    if (auto s = checkStitchParams(params); !s)
        return fail(s.error());
    if (boardLut.grid.width != region.width || boardLut.grid.height != region.height)
        return fail(Errc::invalid_argument, "stitch: the board LUT is " + std::to_string(boardLut.grid.width) + "x" +
                                                std::to_string(boardLut.grid.height) + ", its region " +
                                                std::to_string(region.width) + "x" + std::to_string(region.height));
    const int camW = frames.empty() ? 0 : frames[0].width, camH = frames.empty() ? 0 : frames[0].height;
    for (std::size_t c = 0; c < frames.size(); ++c) {
        const auto& f = frames[c];
        if (f.width != camW || f.height != camH || camW <= 0 || camH <= 0 || f.stride < std::uint32_t(camW) * 6 ||
            f.bytes.size() < std::size_t(f.stride) * std::size_t(camH))
            return fail(Errc::invalid_argument, "stitch: source frame " + std::to_string(c) +
                                                    " is not a " + std::to_string(camW) + "x" +
                                                    std::to_string(camH) + " RGB48 frame like frame 0");
    }
    const std::int64_t black = params.black;
    const std::int64_t fullScale = (std::int64_t(1) << params.bits) - 1 - black;
    const std::size_t k = std::size_t(boardLut.k);
    BoardTile tile;
    for (int v = 0; v < region.height; ++v)
        for (int u = 0; u < region.width; ++u) {
            const std::size_t p = std::size_t(v + region.v0) * std::size_t(panoramaWidth) + std::size_t(u + region.u0);
            std::array<std::uint64_t, 3> acc{};
            std::uint32_t weightSum = 0;
            bool any = false, filler = false;
            for (std::size_t slot = 0; slot < k; ++slot) {
                const auto c = boardLut.at(u, v, int(slot));
                if (c.empty())
                    continue;
                if (c.camera >= frames.size())
                    return fail(Errc::invalid_argument, "stitch: " + pixelName(p, panoramaWidth) +
                                                            " names local camera " + std::to_string(c.camera) +
                                                            ", the board has " + std::to_string(frames.size()));
                any = true;
                if (isFiller(c))
                    filler = true;
                else
                    weightSum += c.weight;
                const auto& src = frames[c.camera];
                int x0 = c.x >> 4, y0 = c.y >> 4, fx = c.x & 15, fy = c.y & 15;
                if (!params.bilinear) {
                    x0 = (c.x + 8) >> 4;
                    y0 = (c.y + 8) >> 4;
                    fx = fy = 0;
                }
                const int x1 = std::min(x0 + 1, camW - 1), y1 = std::min(y0 + 1, camH - 1);
                x0 = std::min(x0, camW - 1);
                y0 = std::min(y0, camH - 1);
                const auto texel = [&](int tx, int ty, std::size_t ch) {
                    const std::size_t at = std::size_t(ty) * src.stride + std::size_t(tx) * 6 + ch * 2;
                    return std::int64_t(src.bytes[at] | src.bytes[at + 1] << 8);
                };
                for (std::size_t ch = 0; ch < 3; ++ch) {
                    const std::int64_t s = (texel(x0, y0, ch) * (16 - fx) * (16 - fy) +
                                            texel(x1, y0, ch) * fx * (16 - fy) + texel(x0, y1, ch) * (16 - fx) * fy +
                                            texel(x1, y1, ch) * fx * fy + 128) >> 8;
                    std::uint64_t r = std::uint64_t(std::max<std::int64_t>(s - black, 0) * 65536 / fullScale);
                    r = (r * c.gain) >> 8;
                    acc[ch] += r * c.weight;
                }
            }
            if (!any)
                continue;
            if (filler) { // the border band: a partial record
                for (auto a : acc)
                    if (a > kPartialAccMax)
                        return fail(Errc::refused, "stitch: " + pixelName(p, panoramaWidth) +
                                                        ": a partial sum exceeds 48 bits");
                PartialRecord record{static_cast<std::uint32_t>(p), acc, static_cast<std::uint16_t>(weightSum)};
                tile.partials.resize(tile.partials.size() + kPartialRecordBytes);
                encodePartial(record, tile.partials.data() + tile.partials.size() - kPartialRecordBytes);
            } else { // an interior pixel it owns: final
                for (std::size_t ch = 0; ch < 3; ++ch)
                    tile.owned.push_back(outputCode(acc[ch] >> 14, params));
            }
        }
    return tile;
}

Result<std::vector<std::uint8_t>> stitchPartitioned(const Partition& partition,
                                                    std::span<const SourceFrame> frames,
                                                    const StitchParams& params)
{
    if (auto s = checkStitchParams(params); !s)
        return fail(s.error());
    for (const auto& board : partition.boards)
        for (int c : board.cameras)
            if (std::size_t(c) >= frames.size())
                return fail(Errc::invalid_argument, "stitch: no source frame for camera " + std::to_string(c));
    const int camW = frames.empty() ? 0 : frames[0].width, camH = frames.empty() ? 0 : frames[0].height;
    for (std::size_t c = 0; c < frames.size(); ++c)
        if (frames[c].width != camW || frames[c].height != camH)
            return fail(Errc::invalid_argument, "stitch: source frame " + std::to_string(c) + " is not a " +
                                                    std::to_string(camW) + "x" + std::to_string(camH) +
                                                    " RGB48 frame like frame 0");
    const int width = partition.grid.width, height = partition.grid.height;
    std::vector<std::uint8_t> panorama(std::size_t(width) * std::size_t(height) * 3, 0);
    const auto put = [&](std::size_t p, const std::array<std::uint64_t, 3>& value) {
        for (std::size_t ch = 0; ch < 3; ++ch)
            panorama[p * 3 + ch] = outputCode(value[ch], params);
    };
    std::vector<std::vector<std::uint8_t>> streams(partition.boards.size()); // partial records per board
    for (std::size_t b = 0; b < partition.boards.size(); ++b) {
        const auto& board = partition.boards[b];
        std::vector<SourceFrame> local;
        for (int c : board.cameras)
            local.push_back(frames[std::size_t(c)]);
        auto tile = stitchBoard(board.lut, board.region, width, local, params);
        if (!tile)
            return fail(Error(tile.error()).context("board " + std::to_string(b) + ": "));
        const auto layout = boardLayout(board.lut, board.region, width);
        if (layout.owned.size() * 3 != tile->owned.size())
            return fail(Errc::invalid_argument, "stitch: board " + std::to_string(b) + " computed " +
                                                    std::to_string(tile->owned.size() / 3) + " owned pixels of " +
                                                    std::to_string(layout.owned.size()));
        for (std::size_t i = 0; i < layout.owned.size(); ++i)
            std::copy_n(tile->owned.data() + 3 * i, 3, panorama.data() + std::size_t(layout.owned[i]) * 3);
        streams[b] = std::move(tile->partials);
    }
    // The concentrator: sum the partials of each border pixel, then finish them as one board would.
    std::map<std::uint32_t, PartialRecord> sums;
    for (const auto& stream : streams)
        for (std::size_t at = 0; at + kPartialRecordBytes <= stream.size(); at += kPartialRecordBytes) {
            const auto record = decodePartial(stream.data() + at);
            auto& sum = sums[record.pixel];
            for (std::size_t ch = 0; ch < 3; ++ch)
                sum.acc[ch] += record.acc[ch];
            sum.weight = static_cast<std::uint16_t>(sum.weight + record.weight);
        }
    if (sums.size() != partition.borderPixels)
        return fail(Errc::invalid_argument, "stitch: partials arrived for " + std::to_string(sums.size()) + " of " +
                                                std::to_string(partition.borderPixels) + " border pixels");
    for (const auto& [pixel, sum] : sums) {
        if (sum.weight != Contribution::kWeightOne)
            return fail(Errc::invalid_argument, "stitch: " + pixelName(pixel, width) + ": the partials' weights sum to " +
                                                    std::to_string(sum.weight) + ", not 16384");
        put(pixel, {sum.acc[0] >> 14, sum.acc[1] >> 14, sum.acc[2] >> 14});
    }
    for (std::size_t p = 0; p < partition.owner.size(); ++p)
        if (partition.owner[p] < 0)
            put(p, {0, 0, 0}); // uncovered: what the stitcher writes for no contribution
    return panorama;
}

std::string boardLutName(std::size_t board) { return "board" + std::to_string(board) + ".lut"; }

namespace {

json manifestOf(const Partition& partition, const Lut& source, const SourceInfo& info,
                const std::vector<std::vector<std::uint8_t>>& files)
{
    json boards = json::array();
    for (std::size_t b = 0; b < partition.boards.size(); ++b) {
        const auto& board = partition.boards[b];
        json ids = json::array();
        for (int c : board.cameras)
            ids.push_back(source.cameras[std::size_t(c)].id);
        const auto& bytes = files[b];
        boards.push_back({{"index", b},
                          {"cameras", board.cameras},
                          {"camera_ids", ids},
                          {"region", {{"u0", board.region.u0}, {"v0", board.region.v0},
                                      {"width", board.region.width}, {"height", board.region.height}}},
                          {"owned_pixels", board.ownedPixels},
                          {"border_pixels", board.borderPixels},
                          {"partial_bytes_per_frame", board.borderPixels * kPartialRecordBytes},
                          {"lut", boardLutName(b)},
                          {"lut_bytes", bytes.size()},
                          {"lut_crc32", hex(crc32(bytes), 8)},
                          {"lut_entries_crc32", hex(lutfmt::header::ENTRIES_CRC::read(bytes), 8)}});
    }
    std::uint64_t boardBytes = 0;
    for (const auto& f : files)
        boardBytes += f.size();
    return {{"format", kManifestFormat},
            {"version", kManifestVersion},
            {"rig", info.rigName},
            {"calibration_hash", hex(partition.calibrationHash, 16)},
            {"source", {{"width", source.grid.width}, {"height", source.grid.height}, {"k", source.k},
                        {"blend", blendModeName(source.blend)}, {"cameras", source.cameras.size()},
                        {"lut_file", info.lutFile}, {"lut_bytes", info.lutBytes},
                        {"lut_entries_crc32", hex(entriesCrc(source), 8)}}},
            {"boards", partition.boards.size()},
            {"owner_rule", "slot0"},
            {"border_pixels", partition.borderPixels},
            {"uncovered_pixels", partition.uncoveredPixels},
            {"partial_record_bytes", kPartialRecordBytes},
            {"border_traffic_bytes_per_frame", borderTrafficBytes(partition)},
            {"board_lut_bytes_total", boardBytes},
            {"board", boards}};
}

Result<std::vector<std::vector<std::uint8_t>>> boardFiles(const Partition& partition)
{
    std::vector<std::vector<std::uint8_t>> files;
    for (std::size_t b = 0; b < partition.boards.size(); ++b) {
        auto bytes = serializeLut(partition.boards[b].lut);
        if (!bytes)
            return fail(Error(bytes.error()).context("board " + std::to_string(b) + ": "));
        files.push_back(std::move(*bytes));
    }
    return files;
}

} // namespace

Result<PartitionSummary> writePartition(const Partition& partition, const Lut& source, const SourceInfo& info,
                                        const std::filesystem::path& dir)
{
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error || !std::filesystem::is_directory(dir))
        return fail(Errc::io, dir.string() + ": cannot create the partition folder: " + error.message());
    // The board files an earlier partition in this folder listed (only those are ours to remove).
    std::vector<std::string> earlier;
    if (std::filesystem::exists(dir / kManifestName)) {
        auto text = readTextFileLimited((dir / kManifestName).string());
        const auto old = text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
        if (old.is_object() && old.contains("board") && old["board"].is_array())
            for (const auto& entry : old["board"])
                if (entry.is_object() && entry.contains("lut") && entry["lut"].is_string()) {
                    const std::string name = entry["lut"].get<std::string>();
                    if (!name.empty() && name.find('/') == std::string::npos && name.front() != '.')
                        earlier.push_back(name);
                }
    }
    // Never write over or remove the LUT being partitioned.
    const auto sourcePath = std::filesystem::weakly_canonical(info.lutFile, error);
    auto isSource = [&](const std::filesystem::path& file) {
        std::error_code ec;
        return !info.lutFile.empty() && std::filesystem::weakly_canonical(file, ec) == sourcePath && !ec;
    };
    for (std::size_t b = 0; b < partition.boards.size(); ++b)
        if (isSource(dir / boardLutName(b)))
            return fail(Errc::invalid_argument, info.lutFile + " is where board " + std::to_string(b) +
                                                    "'s LUT would be written: partition into another folder");
    if (isSource(dir / kManifestName))
        return fail(Errc::invalid_argument, info.lutFile + " is where the manifest would be written");
    auto files = boardFiles(partition);
    if (!files)
        return fail(files.error());
    PartitionSummary summary;
    for (std::size_t b = 0; b < files->size(); ++b) {
        if (auto status = writeFileAtomic((dir / boardLutName(b)).string(), (*files)[b]); !status)
            return fail(status.error());
        summary.boardLutBytes += (*files)[b].size();
    }
    // Board files an earlier, larger partition here listed would only mislead; nothing else goes.
    for (const std::string& name : earlier) {
        bool rewritten = false;
        for (std::size_t b = 0; b < files->size(); ++b)
            rewritten = rewritten || name == boardLutName(b);
        if (rewritten || isSource(dir / name) || !std::filesystem::is_regular_file(dir / name))
            continue;
        if (!std::filesystem::remove(dir / name, error))
            return fail(Errc::io, (dir / name).string() + ": cannot remove the stale board file: " + error.message());
    }
    summary.manifest = manifestOf(partition, source, info, *files).dump(2) + "\n";
    if (auto status = writeFileAtomic((dir / kManifestName).string(), summary.manifest); !status)
        return fail(status.error());
    return summary;
}

namespace {

// The first place where `recorded` differs from `expected` ("board[1].camera_ids: ..."), if any.
std::optional<std::string> firstDifference(const json& recorded, const json& expected, const std::string& path)
{
    const auto name = [&](const std::string& key) { return path.empty() ? key : path + key; };
    if (expected.is_object() && recorded.is_object()) {
        for (const auto& [key, value] : expected.items()) {
            if (!recorded.contains(key))
                return name(key) + " is missing";
            if (auto d = firstDifference(recorded[key], value, name(key) + "."))
                return d;
        }
        for (const auto& [key, value] : recorded.items())
            if (!expected.contains(key))
                return name(key) + " is not a field of the manifest";
        return std::nullopt;
    }
    if (expected.is_array() && recorded.is_array() && expected.size() == recorded.size()) {
        for (std::size_t i = 0; i < expected.size(); ++i)
            if (auto d = firstDifference(recorded[i], expected[i],
                                         (path.empty() ? "" : path.substr(0, path.size() - 1)) + "[" +
                                             std::to_string(i) + "]."))
                return d;
        return std::nullopt;
    }
    if (recorded == expected)
        return std::nullopt;
    const std::string field = path.empty() ? "the manifest" : path.substr(0, path.size() - 1);
    return field + " is " + recorded.dump() + ", the partition gives " + expected.dump();
}

Result<PartitionCheck> checkPartition(const std::filesystem::path& dir, const Lut& source)
{
    const std::string manifestFile = (dir / kManifestName).string();
    if (auto regular = requireRegularFile(manifestFile); !regular) // a FIFO would block the read
        return fail(regular.error());
    auto text = readTextFileLimited(manifestFile);
    if (!text)
        return fail(text.error());
    auto bad = [&](const std::string& what) { return fail(Errc::parse, manifestFile + ": " + what); };
    auto parsed = parseJsonDocument(*text, manifestFile);
    if (!parsed)
        return fail(Errc::parse, parsed.error().message());
    const json manifest = std::move(*parsed);
    if (!manifest.is_object())
        return bad("not a JSON object");
    // The shape first, each field's type named by its path; the checks below compare values.
    {
        JsonReader reader(manifestFile);
        constexpr std::uint64_t big = std::uint64_t(1) << 53;
        reader.string(manifest, "$", "format", true);
        reader.integer(manifest, "$", "version", true, 0, big);
        reader.string(manifest, "$", "calibration_hash", true);
        reader.integer(manifest, "$", "boards", true, 0, big);
        if (const auto* sourceField = reader.member(manifest, "$", "source", true)) {
            if (!sourceField->is_object())
                reader.problem("$.source", "not an object");
            else {
                for (const char* key : {"width", "height", "k", "cameras"})
                    reader.integer(*sourceField, "$.source", key, true, 0, big);
                reader.string(*sourceField, "$.source", "lut_entries_crc32", true);
            }
        }
        if (const auto* list = reader.member(manifest, "$", "board", true)) {
            if (!list->is_array())
                reader.problem("$.board", "not an array");
            else
                for (std::size_t b = 0; b < list->size() && !reader.failed(); ++b) {
                    const json& entry = (*list)[b];
                    const std::string path = "$.board[" + std::to_string(b) + "]";
                    if (!entry.is_object()) {
                        reader.problem(path, "not an object");
                        break;
                    }
                    reader.string(entry, path, "lut", true);
                    reader.integer(entry, path, "index", true, 0, big);
                    reader.string(entry, path, "lut_crc32", true);
                    if (const auto* cameras = reader.member(entry, path, "cameras", true); cameras && !cameras->is_array())
                        reader.problem(path + ".cameras", "not an array");
                    if (const auto* region = reader.member(entry, path, "region", true)) {
                        if (!region->is_object())
                            reader.problem(path + ".region", "not an object");
                        else
                            for (const char* key : {"u0", "v0", "width", "height"})
                                reader.integer(*region, path + ".region", key, true, 0, 1u << 30);
                    }
                }
        }
        if (reader.failed())
            return fail(Errc::parse, reader.error().message());
    }
    std::vector<std::vector<int>> assignment;
    std::vector<std::vector<std::uint8_t>> files;
    std::vector<json> entries;
    json src;
    try {
        if (manifest.at("format") != kManifestFormat || manifest.at("version") != kManifestVersion)
            return bad("not a version-1 camhead-lut-partition manifest");
        if (manifest.at("calibration_hash") != hex(source.calibrationHash, 16))
            return fail(Errc::mismatch, manifestFile + ": calibration hash " +
                                            manifest.at("calibration_hash").get<std::string>() +
                                            " is not the source LUT's " + hex(source.calibrationHash, 16));
        src = manifest.at("source");
        if (src.at("width") != source.grid.width || src.at("height") != source.grid.height ||
            src.at("k") != source.k || src.at("cameras") != source.cameras.size())
            return fail(Errc::mismatch, manifestFile + ": the source LUT is not " + std::to_string(source.grid.width) +
                                            "x" + std::to_string(source.grid.height) + " K=" + std::to_string(source.k) +
                                            " with " + std::to_string(source.cameras.size()) + " cameras as recorded");
        if (src.at("lut_entries_crc32") != hex(entriesCrc(source), 8))
            return fail(Errc::mismatch, manifestFile + ": the source LUT's entries CRC32 " + hex(entriesCrc(source), 8) +
                                            " is not the recorded " + src.at("lut_entries_crc32").dump() +
                                            ": not the LUT this partition was made from");
        const auto& list = manifest.at("board");
        if (!list.is_array() || list.size() != manifest.at("boards").get<std::size_t>() || list.empty())
            return bad("\"boards\" is " + manifest.at("boards").dump() + " but " + std::to_string(list.size()) +
                       " boards are listed");
        for (std::size_t b = 0; b < list.size(); ++b) {
            const auto& entry = list[b];
            if (entry.at("lut") != boardLutName(b) || entry.at("index") != b)
                return bad("board " + std::to_string(b) + " is not listed as index " + std::to_string(b) + ", file " +
                           boardLutName(b));
            std::vector<int> cameras;
            for (const auto& c : entry.at("cameras")) { // as written: 2^64 must not wrap into a camera
                if (!c.is_number_unsigned() || c.get<std::uint64_t>() >= source.cameras.size())
                    return bad("board " + std::to_string(b) + ": camera " + c.dump() + " is not in the source LUT");
                cameras.push_back(int(c.get<std::uint64_t>()));
            }
            assignment.push_back(std::move(cameras));
            entries.push_back(entry);
        }
    } catch (const json::exception& e) {
        return bad(std::string("missing or mistyped field: ") + e.what());
    }
    std::vector<int> boardOf(source.cameras.size(), -1);
    for (std::size_t b = 0; b < assignment.size(); ++b)
        for (int c : assignment[b]) {
            if (c < 0 || std::size_t(c) >= source.cameras.size())
                return bad("board " + std::to_string(b) + ": camera " + std::to_string(c) + " is not in the source LUT");
            if (boardOf[std::size_t(c)] >= 0)
                return fail(Errc::mismatch, manifestFile + ": camera " + std::to_string(c) + " is on boards " +
                                                std::to_string(boardOf[std::size_t(c)]) + " and " + std::to_string(b));
            boardOf[std::size_t(c)] = int(b);
        }
    for (std::size_t c = 0; c < boardOf.size(); ++c)
        if (boardOf[c] < 0)
            return fail(Errc::mismatch, manifestFile + ": camera " + std::to_string(c) + " (" + source.cameras[c].id +
                                            ") is on no board");
    // Every board file: present, the recorded CRC, a valid LUT of the source's calibration and cameras.
    std::vector<Lut> luts;
    std::vector<BoardRegion> regions;
    for (std::size_t b = 0; b < entries.size(); ++b) {
        const std::string file = (dir / boardLutName(b)).string();
        const std::string name = "board " + std::to_string(b) + ": ";
        // A device or FIFO in place of a board file would be read to the cap (2 GiB of /dev/zero).
        if (auto regular = requireRegularFile(file); !regular)
            return fail(Error(regular.error()).context(name));
        auto bytes = readFileLimited(file, std::size_t(2) << 30);
        if (!bytes)
            return fail(Error(bytes.error()).context(name));
        if (hex(crc32(*bytes), 8) != entries[b].value("lut_crc32", ""))
            return fail(Errc::mismatch, name + file + ": CRC32 " + hex(crc32(*bytes), 8) + " is not the manifest's " +
                                            entries[b].value("lut_crc32", "(none)"));
        auto lut = parseLut(*bytes, file);
        if (!lut)
            return fail(Error(lut.error()).context(name));
        if (lut->calibrationHash != source.calibrationHash)
            return fail(Errc::mismatch, name + file + ": calibration hash " + hex(lut->calibrationHash, 16) +
                                            " is not the source LUT's " + hex(source.calibrationHash, 16));
        if (lut->k != source.k || lut->blend != source.blend || lut->cameras.size() != assignment[b].size())
            return fail(Errc::mismatch, name + file + ": K, blend or camera count differ from the source and manifest");
        for (std::size_t i = 0; i < assignment[b].size(); ++i)
            if (lut->cameras[i].id != source.cameras[std::size_t(assignment[b][i])].id)
                return fail(Errc::mismatch, name + file + ": local camera " + std::to_string(i) + " is \"" +
                                                lut->cameras[i].id + "\", the source's camera " +
                                                std::to_string(assignment[b][i]) + " is \"" +
                                                source.cameras[std::size_t(assignment[b][i])].id + "\"");
        BoardRegion region;
        try {
            const auto& r = entries[b].at("region");
            region = {r.at("u0").get<int>(), r.at("v0").get<int>(), r.at("width").get<int>(), r.at("height").get<int>()};
        } catch (const json::exception& e) {
            return bad(name + "region: " + e.what());
        }
        if (region.width != lut->grid.width || region.height != lut->grid.height || region.u0 < 0 || region.v0 < 0 ||
            region.u0 + region.width > source.grid.width || region.v0 + region.height > source.grid.height)
            return fail(Errc::mismatch, name + "the region of the manifest does not fit " + file + " and the panorama");
        files.push_back(std::move(*bytes));
        luts.push_back(std::move(*lut));
        regions.push_back(region);
    }
    // Pixel by pixel: each board's contributions are the source's (each matched once), at most one
    // board computes a pixel whole, and every source contribution is on some board.
    const std::size_t k = std::size_t(source.k);
    const int width = source.grid.width;
    std::vector<std::uint8_t> matched(source.pixelCount(), 0);  // bit s: source slot s found
    std::vector<std::int8_t> whole(source.pixelCount(), -1);     // the board holding all of it
    std::vector<std::uint64_t> owned(luts.size(), 0), border(luts.size(), 0);
    // Each non-filler contribution of a board pixel is an unmatched word of the source pixel.
    const auto matchContributions = [&](const std::uint64_t* words, std::size_t b, std::size_t p) -> Status {
        for (std::size_t s = 0; s < k; ++s) {
            const auto c = Contribution::unpack(words[s]);
            if (c.empty() || isFiller(c))
                continue;
            const auto global = withCamera(words[s], unsigned(assignment[b][c.camera]));
            std::size_t slot = 0;
            while (slot < k && (source.entries[p * k + slot] != global || (matched[p] >> slot & 1)))
                ++slot;
            if (slot == k)
                return fail(Errc::mismatch, "board " + std::to_string(b) + ": " + pixelName(p, width) +
                                                ": a contribution of camera " +
                                                source.cameras[ent::CAMERA::get(global)].id +
                                                " is not in the source LUT, or is in two board LUTs");
            matched[p] = static_cast<std::uint8_t>(matched[p] | 1u << slot);
        }
        return ok();
    };
    PartitionCheck check;
    check.boards = luts.size();
    check.pixels = source.pixelCount();
    // First who computes what (a pixel owned twice is named as such), then the contributions.
    for (int pass = 0; pass < 2; ++pass)
    for (std::size_t b = 0; b < luts.size(); ++b) {
        const auto& region = regions[b];
        for (int v = 0; v < region.height; ++v)
            for (int u = 0; u < region.width; ++u) {
                const std::size_t p = std::size_t(v + region.v0) * std::size_t(width) + std::size_t(u + region.u0);
                const auto* words = &luts[b].entries[(std::size_t(v) * std::size_t(region.width) + std::size_t(u)) * k];
                if (pass == 1) {
                    if (auto status = matchContributions(words, b, p); !status)
                        return fail(status.error());
                    continue;
                }
                std::uint32_t weight = 0;
                for (std::size_t s = 0; s < k; ++s)
                    if (const auto c = Contribution::unpack(words[s]); !c.empty() && !isFiller(c))
                        weight += c.weight;
                if (weight == Contribution::kWeightOne) {
                    if (whole[p] >= 0)
                        return fail(Errc::mismatch, pixelName(p, width) + " is owned twice: boards " +
                                                        std::to_string(whole[p]) + " and " + std::to_string(b) +
                                                        " both compute all of it");
                    whole[p] = static_cast<std::int8_t>(b);
                } else if (weight > 0) {
                    ++border[b];
                }
            }
    }
    for (std::size_t p = 0; p < source.pixelCount(); ++p) {
        int owner = -1;
        for (std::size_t s = 0; s < k; ++s) {
            const auto c = Contribution::unpack(source.entries[p * k + s]);
            if (c.empty())
                continue;
            ++check.contributions;
            if (owner < 0)
                owner = boardOf[c.camera];
            if (!(matched[p] >> s & 1))
                return fail(Errc::mismatch, pixelName(p, width) + ": the contribution of camera " +
                                                source.cameras[c.camera].id + " (slot " + std::to_string(s) +
                                                ") is in no board's LUT");
        }
        if (owner >= 0)
            ++owned[std::size_t(owner)];
        if (owner >= 0 && whole[p] < 0)
            ++check.borderPixels;
        if (whole[p] >= 0 && whole[p] != owner)
            return fail(Errc::mismatch, pixelName(p, width) + " is computed by board " + std::to_string(whole[p]) +
                                            ", its owner is board " + std::to_string(owner));
    }
    for (std::size_t b = 0; b < luts.size(); ++b)
        if (entries[b].value("owned_pixels", std::uint64_t(0)) != owned[b] ||
            entries[b].value("border_pixels", std::uint64_t(0)) != border[b])
            return fail(Errc::mismatch, manifestFile + ": board " + std::to_string(b) + " owns " +
                                            std::to_string(owned[b]) + " pixels and sends " + std::to_string(border[b]) +
                                            " border partials, not the recorded " + entries[b].value("owned_pixels", json()).dump() +
                                            " and " + entries[b].value("border_pixels", json()).dump());
    if (manifest.value("border_pixels", std::uint64_t(0)) != check.borderPixels)
        return fail(Errc::mismatch, manifestFile + ": " + std::to_string(check.borderPixels) +
                                        " border pixels, not the recorded " + manifest.value("border_pixels", json()).dump());
    // Last, the bytes: the files are what partitionLut makes of the source for this assignment.
    auto again = partitionLut(source, assignment);
    if (!again)
        return fail(again.error());
    auto expected = boardFiles(*again);
    if (!expected)
        return fail(expected.error());
    for (std::size_t b = 0; b < files.size(); ++b)
        if (files[b] != (*expected)[b])
            return fail(Errc::mismatch, "board " + std::to_string(b) + ": " + boardLutName(b) +
                                            " is not the deterministic partition of the source LUT");
    // And every other field of the manifest (camera ids, byte counts, CRCs, traffic, blend, ...)
    // is what writePartition records for it: the manifest is regenerated and compared whole. What
    // the source LUT cannot tell (the rig's name, where the LUT file was, its size) is taken as
    // recorded.
    SourceInfo info;
    info.rigName = manifest.value("rig", "");
    info.lutFile = src.value("lut_file", "");
    info.lutBytes = src.value("lut_bytes", std::uint64_t(0));
    const json regenerated = manifestOf(*again, source, info, *expected);
    if (auto where = firstDifference(manifest, regenerated, ""))
        return fail(Errc::mismatch, manifestFile + ": " + *where);
    check.manifest = *text;
    return check;
}

} // namespace

Result<PartitionCheck> verifyPartition(const std::filesystem::path& dir, const Lut& source)
{
    try {
        return checkPartition(dir, source);
    } catch (const nlohmann::json::exception& e) { // a field of the wrong type read after the first checks
        return fail(Errc::parse, (dir / kManifestName).string() + ": mistyped field: " + e.what());
    }
}

} // namespace camhead::lut
