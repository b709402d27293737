// Partitioned LUTs (issue #22 item 2, docs/lut-partition.md): coverage (every pixel owned once,
// every contribution on one board), determinism, the partitioned golden stitch bit-exact against
// the single-board StitcherModel, verifyPartition's refusals, and camhead-lut partition / verify.
#include "camhead/calib/rig_import.hpp"
#include "camhead/base/crc32.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/partition.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/regmap.hpp"

#include "../flash/command.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <unistd.h>

using namespace camhead;
namespace fs = std::filesystem;
namespace st = camhead::regs::panohead::stitcher;

namespace {

const fs::path rigs = fs::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

const calib::Rig& rig(const std::string& name)
{
    static std::map<std::string, calib::Rig> cache;
    auto it = cache.find(name);
    if (it == cache.end()) {
        auto loaded = calib::loadRig(rigs / name, calib::RigFormat::camhead);
        REQUIRE(loaded);
        it = cache.emplace(name, std::move(*loaded)).first;
    }
    return it->second;
}

lut::Lut buildLut(const std::string& rigName, int width, int height, lut::BlendMode blend, int k)
{
    auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, width, height));
    REQUIRE(grid);
    lut::BuildOptions options;
    options.blend = blend;
    options.k = k;
    options.sigmaR = 0; // not adaptive: partitionLut refuses the range term
    options.sigmaD = 60;
    auto built = lut::buildLut(rig(rigName), *grid, options);
    REQUIRE(built);
    return std::move(built->lut);
}

// Independent of partitionLut's own bookkeeping: every source contribution is in exactly one
// board LUT (by global camera), boards hold nothing else, and every covered pixel is computed
// whole by at most one board, owned by the board of its first contribution.
void checkCoverage(const lut::Lut& source, const lut::Partition& part)
{
    const std::size_t k = std::size_t(source.k);
    const int width = source.grid.width;
    std::vector<std::map<std::uint64_t, int>> seen(source.pixelCount());
    std::vector<int> whole(source.pixelCount(), 0);
    std::uint64_t owned = 0;
    for (std::size_t b = 0; b < part.boards.size(); ++b) {
        const auto& board = part.boards[b];
        owned += board.ownedPixels;
        // A board LUT is a valid v1 LUT (unity weights thanks to the filler).
        auto bytes = lut::serializeLut(board.lut);
        REQUIRE(bytes);
        REQUIRE(lut::parseLut(*bytes, "board"));
        for (int v = 0; v < board.region.height; ++v)
            for (int u = 0; u < board.region.width; ++u) {
                const std::size_t p = std::size_t(v + board.region.v0) * std::size_t(width) + std::size_t(u + board.region.u0);
                std::uint32_t weight = 0;
                for (int s = 0; s < source.k; ++s) {
                    auto c = board.lut.at(u, v, s);
                    if (c.empty() || lut::isFiller(c))
                        continue;
                    weight += c.weight;
                    c.camera = static_cast<std::uint8_t>(board.cameras[c.camera]);
                    ++seen[p][c.pack()];
                }
                if (weight == lut::Contribution::kWeightOne) {
                    ++whole[p];
                    CHECK(part.owner[p] == int(b));
                }
            }
    }
    std::uint64_t contributions = 0, border = 0;
    for (std::size_t p = 0; p < source.pixelCount(); ++p) {
        std::map<std::uint64_t, int> expected;
        for (std::size_t s = 0; s < k; ++s)
            if (!lut::Contribution::unpack(source.entries[p * k + s]).empty())
                ++expected[source.entries[p * k + s]];
        contributions += expected.size();
        if (seen[p] != expected)
            FAIL("pixel " << p << ": the boards' contributions are not the source's");
        REQUIRE(whole[p] <= 1);
        if (!expected.empty() && whole[p] == 0)
            ++border;
        if (expected.empty())
            REQUIRE(part.owner[p] == -1);
    }
    CHECK(contributions > 0);
    CHECK(border == part.borderPixels);
    CHECK(owned + part.uncoveredPixels == source.pixelCount());
}

std::vector<std::vector<std::uint8_t>> serialized(const lut::Partition& part)
{
    std::vector<std::vector<std::uint8_t>> files;
    for (const auto& board : part.boards) {
        auto bytes = lut::serializeLut(board.lut);
        REQUIRE(bytes);
        files.push_back(std::move(*bytes));
    }
    return files;
}

// Random RGB48 frames of 12-bit codes, shared round-robin by the cameras (the model's CAM_BASE
// may point several cameras at one frame).
struct Frames {
    int width = 0, height = 0;
    std::uint32_t stride = 0;
    std::vector<std::vector<std::uint8_t>> distinct;

    // Codes low .. low + span - 1.
    Frames(int w, int h, int count, std::uint32_t seed, std::uint32_t low = 0, std::uint32_t span = 4096)
        : width(w), height(h), stride(std::uint32_t(w) * 6)
    {
        std::uint32_t state = seed;
        for (int f = 0; f < count; ++f) {
            std::vector<std::uint8_t> bytes(std::size_t(stride) * std::size_t(h));
            for (std::size_t i = 0; i < bytes.size(); i += 2) {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                const std::uint16_t code = static_cast<std::uint16_t>(low + state % span);
                bytes[i] = static_cast<std::uint8_t>(code);
                bytes[i + 1] = static_cast<std::uint8_t>(code >> 8);
            }
            distinct.push_back(std::move(bytes));
        }
    }
    std::vector<lut::SourceFrame> perCamera(std::size_t cameras) const
    {
        std::vector<lut::SourceFrame> frames;
        for (std::size_t c = 0; c < cameras; ++c)
            frames.push_back({width, height, stride, distinct[c % distinct.size()]});
        return frames;
    }
};

// The single-board golden stitch: StitcherModel running `lutBytes` over the frames; camera c
// reads frame globalOf[c]. RGB888, rows packed.
std::vector<std::uint8_t> modelStitch(const std::vector<std::uint8_t>& lutBytes, const Frames& frames,
                                      const std::vector<int>& globalOf, const lut::StitchParams& params)
{
    const std::uint64_t base = 0x1000'0000;
    const std::size_t frameBytes = frames.distinct[0].size();
    const auto lut = lut::parseLut(lutBytes, "model");
    REQUIRE(lut);
    const std::uint32_t outW = std::uint32_t(lut->grid.width), outH = std::uint32_t(lut->grid.height);
    const std::uint32_t outStride = (outW * 3 + 63) / 64 * 64;
    const std::uint64_t camAddr = base + (lutBytes.size() + 4095) / 4096 * 4096;
    const std::uint64_t outAddr = camAddr + frames.distinct.size() * ((frameBytes + 4095) / 4096 * 4096);
    hal::emu::EmuMemory memory(base, std::size_t(outAddr - base) + std::size_t(outStride) * outH);
    hal::emu::StitcherModel model("stitcher", *regs::findDesign("panohead")->findIpCore("stitcher"), memory, 4, {});
    auto put = [&](std::uint64_t at, std::span<const std::uint8_t> bytes) {
        auto window = memory.map(at, bytes.size());
        REQUIRE(window);
        std::copy(bytes.begin(), bytes.end(), window->begin());
    };
    put(base, lutBytes);
    for (std::size_t f = 0; f < frames.distinct.size(); ++f)
        put(camAddr + f * ((frameBytes + 4095) / 4096 * 4096), frames.distinct[f]);
    REQUIRE(globalOf.size() <= 8);
    auto write = [&](std::uint32_t offset, std::uint32_t value) { REQUIRE(model.mmioWrite(offset, value)); };
    write(st::LUT_ADDR_LO::offset, std::uint32_t(base));
    write(st::LUT_SIZE::offset, std::uint32_t(lutBytes.size()));
    write(st::LUT_CRC_EXPECTED::offset, crc32(std::span<const std::uint8_t>(lutBytes).subspan(
                                            lut::LutFormat::headerBytes(lut->cameras.size()))));
    write(st::LUT_K::offset, std::uint32_t(lut->k));
    for (std::size_t c = 0; c < globalOf.size(); ++c)
        write(st::CAM_BASE::offset(std::uint32_t(c)),
              std::uint32_t(camAddr + std::size_t(globalOf[c]) % frames.distinct.size() *
                                          ((frameBytes + 4095) / 4096 * 4096)));
    write(st::CAM_STRIDE::offset, frames.stride);
    write(st::CAM_SIZE::offset, st::CAM_SIZE::WIDTH::make(std::uint32_t(frames.width)) |
                                    st::CAM_SIZE::HEIGHT::make(std::uint32_t(frames.height)));
    write(st::SOURCE_LEVELS::offset, st::SOURCE_LEVELS::BLACK::make(params.black) |
                                         st::SOURCE_LEVELS::BITS::make(std::uint32_t(params.bits)));
    write(st::TONEMAP_SCALE::offset, params.scale);
    write(st::OUT_WIDTH::offset, outW);
    write(st::OUT_HEIGHT::offset, outH);
    write(st::OUT_ADDR::offset(0), std::uint32_t(outAddr));
    write(st::OUT_STRIDE::offset, outStride);
    write(st::CTRL::offset, st::CTRL::START::make(1) | st::CTRL::BILINEAR::make(params.bilinear ? 1 : 0));
    INFO(model.lastError());
    REQUIRE(*model.peek("ERR_CODE") == st::ERR_CODE::CODE::NONE);
    std::vector<std::uint8_t> out;
    auto window = memory.map(outAddr, std::size_t(outStride) * outH);
    REQUIRE(window);
    for (std::uint32_t v = 0; v < outH; ++v)
        out.insert(out.end(), window->begin() + std::ptrdiff_t(v * outStride),
                   window->begin() + std::ptrdiff_t(v * outStride + outW * 3));
    return out;
}

std::vector<int> identity(std::size_t n)
{
    std::vector<int> ids(n);
    for (std::size_t i = 0; i < n; ++i)
        ids[i] = int(i);
    return ids;
}

struct Scratch {
    fs::path path;
    Scratch()
    {
        char pattern[] = "/tmp/camhead-partition-XXXXXX";
        REQUIRE(::mkdtemp(pattern));
        path = pattern;
    }
    ~Scratch()
    {
        std::error_code ignored;
        fs::remove_all(path, ignored);
    }
};

std::vector<std::uint8_t> readBytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& file, const std::vector<std::uint8_t>& bytes)
{
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// Rewrites board `b`'s file and its CRC in the manifest (so only the deeper checks can object).
void replaceBoard(const fs::path& dir, std::size_t b, const std::vector<std::uint8_t>& bytes)
{
    writeBytes(dir / lut::boardLutName(b), bytes);
    std::ifstream in(dir / lut::kManifestName);
    auto manifest = nlohmann::json::parse(in);
    manifest["board"][b]["lut_crc32"] = hex(crc32(bytes), 8);
    std::ofstream(dir / lut::kManifestName, std::ios::trunc) << manifest.dump(2);
}

} // namespace

TEST_CASE("a partition owns every pixel once and holds every contribution once", "[lut][partition]")
{
    for (const auto& [rigName, k] : {std::pair<std::string, int>{"ring8-imx219.json", 2},
                                     {"hemisphere49-vga.json", 3}}) {
        const auto source = buildLut(rigName, 256, 128, lut::BlendMode::feather, k);
        for (int n : {2, 3, 7}) {
            INFO(rigName << " over " << n << " boards");
            auto part = lut::partitionLut(source, lut::contiguousAssignment(int(source.cameras.size()), n));
            REQUIRE(part);
            REQUIRE(part->boards.size() == std::size_t(n));
            checkCoverage(source, *part);
            CHECK(part->borderPixels > 0);
            CHECK(lut::borderTrafficBytes(*part) > part->borderPixels * lut::kPartialRecordBytes);
            // Compact: every board computes less than the whole panorama.
            for (const auto& board : part->boards)
                CHECK(board.lut.pixelCount() < source.pixelCount());
        }
    }
}

TEST_CASE("partitionLut: same input, same bytes; an explicit assignment; refusals", "[lut][partition]")
{
    const auto source = buildLut("ring8-imx219.json", 128, 64, lut::BlendMode::gaussian, 3);
    const auto assignment = lut::contiguousAssignment(8, 3);
    CHECK(assignment == std::vector<std::vector<int>>{{0, 1}, {2, 3, 4}, {5, 6, 7}});
    auto a = lut::partitionLut(source, assignment);
    auto b = lut::partitionLut(source, assignment);
    REQUIRE(a);
    REQUIRE(b);
    CHECK(serialized(*a) == serialized(*b));
    CHECK(a->owner == b->owner);
    // Interleaved cameras: a valid partition too, a different one.
    auto odd = lut::partitionLut(source, {{0, 2, 4, 6}, {1, 3, 5, 7}});
    REQUIRE(odd);
    checkCoverage(source, *odd);
    CHECK(odd->boards[1].cameras == std::vector<int>{1, 3, 5, 7});

    CHECK(!lut::partitionLut(source, {{0, 1, 2, 3}, {3, 4, 5, 6, 7}})); // camera 3 twice
    CHECK(!lut::partitionLut(source, {{0, 1, 2}, {4, 5, 6, 7}}));        // camera 3 nowhere
    CHECK(!lut::partitionLut(source, {{0, 1, 2, 3, 4, 5, 6, 7}, {}}));   // an empty board
    CHECK(!lut::partitionLut(source, {{0, 1, 2, 3, 4, 5, 6, 9}}));       // no camera 9
    auto adaptive = source;
    adaptive.sigmaR = 1.0 / 30;
    bool ranged = false;
    for (auto& word : adaptive.entries)
        if (!lut::Contribution::unpack(word).empty() && !ranged) {
            word |= lutfmt::entry::RANGE::make(1);
            ranged = true;
        }
    auto refused = lut::partitionLut(adaptive, assignment);
    REQUIRE(!refused);
    CHECK_THAT(refused.error().message(), Catch::Contains("adaptive Gaussian"));
}

TEST_CASE("partial records: 24 bytes, little-endian, 48-bit sums", "[lut][partition]")
{
    lut::PartialRecord record{0x01020304u, {0xa1a2a3a4a5a6ull, 1, lut::kPartialAccMax}, 16383};
    std::array<std::uint8_t, lut::kPartialRecordBytes> bytes{};
    lut::encodePartial(record, bytes.data());
    CHECK(bytes[0] == 0x04);
    CHECK(bytes[3] == 0x01);
    CHECK(bytes[4] == 0xa6);
    CHECK(bytes[9] == 0xa1);
    CHECK(bytes[10] == 1);
    CHECK(bytes[21] == 0xff);
    CHECK(bytes[22] == 0xff);
    CHECK(bytes[23] == 0x3f);
    const auto back = lut::decodePartial(bytes.data());
    CHECK(back.pixel == record.pixel);
    CHECK(back.acc == record.acc);
    CHECK(back.weight == record.weight);
}

TEST_CASE("stitchPartitioned is bit-exact with the single-board StitcherModel (ring8)", "[lut][partition][stitch]")
{
    const Frames frames(1640, 1232, 2, 0x2545f491u);
    const auto perCamera = frames.perCamera(8);
    // Dim frames (codes 64..71 over black 64) at a 256x tone-map scale: one output code per
    // unit of acc >> 14, so an error of one in the finished sum shows in the bytes.
    const Frames dim(1640, 1232, 2, 0x6c078965u, 64, 8);
    const auto dimPerCamera = dim.perCamera(8);
    for (auto blend : {lut::BlendMode::feather, lut::BlendMode::gaussian})
        for (int k : {2, 3, 4}) {
            const auto source = buildLut("ring8-imx219.json", 192, 96, blend, k);
            auto bytes = lut::serializeLut(source);
            REQUIRE(bytes);
            for (bool bilinear : {true, false}) {
                const lut::StitchParams params{bilinear, 64, 12, 65536 + 9000};
                const auto golden = modelStitch(*bytes, frames, identity(8), params);
                for (int n : {2, 3}) {
                    INFO(lut::blendModeName(blend) << " K=" << k << " bilinear " << bilinear << " N=" << n);
                    auto part = lut::partitionLut(source, lut::contiguousAssignment(8, n));
                    REQUIRE(part);
                    REQUIRE(part->borderPixels > 0);
                    auto stitched = lut::stitchPartitioned(*part, perCamera, params);
                    REQUIRE(stitched);
                    CHECK(*stitched == golden);
                }
                const lut::StitchParams fine{bilinear, 64, 12, 256u << 16};
                auto part = lut::partitionLut(source, lut::contiguousAssignment(8, 3));
                REQUIRE(part);
                auto stitched = lut::stitchPartitioned(*part, dimPerCamera, fine);
                REQUIRE(stitched);
                const auto dimGolden = modelStitch(*bytes, dim, identity(8), fine);
                CHECK(*stitched == dimGolden);
                // Not clipped to a few codes: the codes carry the sums' low bits.
                CHECK(std::set<std::uint8_t>(dimGolden.begin(), dimGolden.end()).size() >= 64);
                CHECK(std::count(dimGolden.begin(), dimGolden.end(), std::uint8_t{255}) < std::ptrdiff_t(dimGolden.size() / 8));
            }
        }
}

TEST_CASE("hemisphere49 over 7 boards: each board LUT runs on StitcherModel, the assembly equals one board",
          "[lut][partition][stitch]")
{
    const Frames frames(640, 480, 3, 0x9e3779b9u);
    const auto perCamera = frames.perCamera(49);
    const auto source = buildLut("hemisphere49-vga.json", 256, 128, lut::BlendMode::feather, 3);
    const lut::StitchParams params{true, 64, 12, 65536};
    auto single = lut::partitionLut(source, lut::contiguousAssignment(49, 1));
    REQUIRE(single);
    auto whole = lut::stitchPartitioned(*single, perCamera, params);
    REQUIRE(whole);
    for (int n : {2, 3}) {
        auto coarse = lut::partitionLut(source, lut::contiguousAssignment(49, n));
        REQUIRE(coarse);
        auto assembled = lut::stitchPartitioned(*coarse, perCamera, params);
        REQUIRE(assembled);
        CHECK(*assembled == *whole);
    }
    auto part = lut::partitionLut(source, lut::contiguousAssignment(49, 7));
    REQUIRE(part);
    auto stitched = lut::stitchPartitioned(*part, perCamera, params);
    REQUIRE(stitched);
    CHECK(*stitched == *whole);
    // Each board's own LUT through the model (7 cameras fit its 8 inputs): the pixels it owns
    // outside the border band are the assembled panorama's, byte for byte.
    const std::size_t width = std::size_t(source.grid.width);
    for (std::size_t b = 0; b < part->boards.size(); ++b) {
        const auto& board = part->boards[b];
        auto bytes = lut::serializeLut(board.lut);
        REQUIRE(bytes);
        const auto tile = modelStitch(*bytes, frames, board.cameras, params);
        std::size_t compared = 0;
        for (int v = 0; v < board.region.height; ++v)
            for (int u = 0; u < board.region.width; ++u) {
                const std::size_t p = std::size_t(v + board.region.v0) * width + std::size_t(u + board.region.u0);
                if (part->border(p) || part->owner[p] != int(b))
                    continue;
                ++compared;
                const std::size_t t = (std::size_t(v) * std::size_t(board.region.width) + std::size_t(u)) * 3;
                if (!std::equal(tile.begin() + std::ptrdiff_t(t), tile.begin() + std::ptrdiff_t(t + 3),
                                stitched->begin() + std::ptrdiff_t(p * 3)))
                    FAIL("board " << b << " pixel " << p << " differs from the model");
            }
        CHECK(compared > 0);
    }
    // A lost partial is refused, not blended from what is left.
    auto broken = *part;
    broken.borderPixels += 1;
    CHECK(!lut::stitchPartitioned(broken, perCamera, params));
}

TEST_CASE("verifyPartition accepts a written partition and names each tampering", "[lut][partition][verify]")
{
    const auto source = buildLut("ring8-imx219.json", 128, 64, lut::BlendMode::feather, 2);
    auto part = lut::partitionLut(source, lut::contiguousAssignment(8, 3));
    REQUIRE(part);
    Scratch scratch;
    const auto dir = scratch.path / "p";
    auto summary = lut::writePartition(*part, source, {"ring8", "/nowhere/ring8.lut", 12345}, dir);
    REQUIRE(summary);
    const auto pristine = serialized(*part);
    const auto manifestText = summary->manifest;
    const auto manifest = nlohmann::json::parse(manifestText);
    CHECK(manifest["boards"] == 3);
    CHECK(manifest["rig"] == "ring8");
    CHECK(manifest["calibration_hash"] == hex(source.calibrationHash, 16));
    CHECK(manifest["border_pixels"] == part->borderPixels);
    auto good = lut::verifyPartition(dir, source);
    REQUIRE(good);
    // Rewriting the folder with fewer boards leaves no stale board file behind.
    auto two = lut::partitionLut(source, lut::contiguousAssignment(8, 2));
    REQUIRE(two);
    REQUIRE(lut::writePartition(*two, source, {"ring8", "/nowhere/ring8.lut", 12345}, scratch.path / "q"));
    REQUIRE(lut::writePartition(*part, source, {"ring8", "/nowhere/ring8.lut", 12345}, scratch.path / "q"));
    REQUIRE(lut::writePartition(*two, source, {"ring8", "/nowhere/ring8.lut", 12345}, scratch.path / "q"));
    CHECK(!fs::exists(scratch.path / "q" / lut::boardLutName(2)));
    CHECK(lut::verifyPartition(scratch.path / "q", source));
    // Files the folder held before, that no earlier manifest listed, stay; the LUT being
    // partitioned is never written over.
    const auto mine = scratch.path / "r";
    fs::create_directories(mine);
    std::ofstream(mine / lut::boardLutName(5)) << "someone's file";
    REQUIRE(lut::writePartition(*two, source, {"ring8", "/nowhere/ring8.lut", 12345}, mine));
    CHECK(fs::exists(mine / lut::boardLutName(5)));
    std::ofstream(mine / "source.lut") << "the source";
    fs::copy_file(mine / "source.lut", mine / lut::boardLutName(0), fs::copy_options::overwrite_existing);
    auto onSource = lut::writePartition(*two, source, {"ring8", (mine / lut::boardLutName(0)).string(), 10}, mine);
    REQUIRE_FALSE(onSource);
    CHECK(onSource.error().message().find("partition into another folder") != std::string::npos);
    std::ifstream kept(mine / lut::boardLutName(0));
    CHECK(std::string(std::istreambuf_iterator<char>(kept), {}) == "the source");
    CHECK(good->boards == 3);
    CHECK(good->borderPixels == part->borderPixels);
    auto restore = [&] {
        for (std::size_t b = 0; b < pristine.size(); ++b)
            writeBytes(dir / lut::boardLutName(b), pristine[b]);
        std::ofstream(dir / lut::kManifestName, std::ios::trunc) << manifestText;
        REQUIRE(lut::verifyPartition(dir, source));
    };
    auto refusal = [&] {
        auto result = lut::verifyPartition(dir, source);
        REQUIRE(!result);
        return result.error().message();
    };

    SECTION("a tampered board LUT")
    {
        auto bytes = pristine[1];
        bytes[bytes.size() - 5] ^= 0x10;
        writeBytes(dir / lut::boardLutName(1), bytes);
        CHECK_THAT(refusal(), Catch::Contains("board 1") && Catch::Contains("CRC32"));
        replaceBoard(dir, 1, bytes); // the manifest agrees: the LUT's own entries CRC objects
        CHECK_THAT(refusal(), Catch::Contains("entries CRC32 mismatch"));
    }
    SECTION("a missing board")
    {
        fs::remove(dir / lut::boardLutName(2));
        CHECK_THAT(refusal(), Catch::Contains("board 2") && Catch::Contains("board2.lut"));
        restore();
        auto edited = manifest;
        edited["board"].erase(2);
        edited["boards"] = 2;
        std::ofstream(dir / lut::kManifestName, std::ios::trunc) << edited.dump(2);
        CHECK_THAT(refusal(), Catch::Contains("is on no board"));
    }
    SECTION("a pixel owned twice")
    {
        // Board 0 also computes a pixel that board 1 computes whole (same words, its own camera 0).
        auto lut0 = part->boards[0].lut;
        const auto& b1 = part->boards[1];
        bool planted = false;
        for (int v = 0; v < b1.region.height && !planted; ++v)
            for (int u = 0; u < b1.region.width && !planted; ++u) {
                const int gu = u + b1.region.u0, gv = v + b1.region.v0;
                const std::size_t p = std::size_t(gv) * std::size_t(source.grid.width) + std::size_t(gu);
                if (part->border(p) || part->owner[p] != 1 || !part->boards[0].region.contains(gu, gv))
                    continue;
                const int lu = gu - part->boards[0].region.u0, lv = gv - part->boards[0].region.v0;
                if (!lut0.at(lu, lv, 0).empty())
                    continue;
                for (int s = 0; s < source.k; ++s) {
                    auto c = b1.lut.at(u, v, s);
                    if (!c.empty())
                        c.camera = 0;
                    lut0.entries[(std::size_t(lv) * std::size_t(lut0.grid.width) + std::size_t(lu)) * std::size_t(source.k) +
                                 std::size_t(s)] = c.pack();
                }
                planted = true;
            }
        REQUIRE(planted);
        auto bytes = lut::serializeLut(lut0);
        REQUIRE(bytes);
        replaceBoard(dir, 0, *bytes);
        CHECK_THAT(refusal(), Catch::Contains("owned twice"));
    }
    SECTION("a wrong calibration hash")
    {
        auto other = source;
        other.calibrationHash ^= 1;
        auto result = lut::verifyPartition(dir, other);
        REQUIRE(!result);
        CHECK_THAT(result.error().message(), Catch::Contains("calibration hash"));
        // Same calibration, another LUT (one entry changed): not the source of this partition.
        auto changed = source;
        changed.entries[changed.entries.size() / 2] ^= lutfmt::entry::X::make(1);
        result = lut::verifyPartition(dir, changed);
        REQUIRE(!result);
        CHECK_THAT(result.error().message(), Catch::Contains("not the LUT this partition was made from"));
        // A board LUT of another calibration, under a manifest that agrees on its CRC.
        auto lut2 = part->boards[2].lut;
        lut2.calibrationHash ^= 1;
        auto bytes = lut::serializeLut(lut2);
        REQUIRE(bytes);
        replaceBoard(dir, 2, *bytes);
        CHECK_THAT(refusal(), Catch::Contains("board 2") && Catch::Contains("calibration hash"));
    }
    SECTION("a manifest whose counts are not the files', or mistyped")
    {
        auto mistyped = manifest;
        mistyped["board"][1]["lut_crc32"] = 7;
        std::ofstream(dir / lut::kManifestName, std::ios::trunc) << mistyped.dump(2);
        CHECK_THAT(refusal(), Catch::Contains("partition.json: $.board[1].lut_crc32: expected a string, got 7"));
        // Each mistyped field is named by its JSON path, not by the JSON library's wording.
        for (const auto& [edit, what] :
             std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>>{
                 {[](auto& m) { m["source"]["width"] = "wide"; }, "$.source.width: "},
                 {[](auto& m) { m["board"][0]["cameras"] = 3; }, "$.board[0].cameras: not an array"},
                 {[](auto& m) { m["board"][2]["region"]["u0"] = -1; }, "$.board[2].region.u0: "},
                 {[](auto& m) { m["board"][1].erase("index"); }, "$.board[1].index: missing"},
                 {[](auto& m) { m["board"] = "all"; }, "$.board: not an array"},
                 {[](auto& m) { m["version"] = nullptr; }, "$.version: "}}) {
            auto edited = manifest;
            edit(edited);
            std::ofstream(dir / lut::kManifestName, std::ios::trunc) << edited.dump(2);
            INFO(what);
            const auto message = refusal();
            CHECK_THAT(message, Catch::Contains(what));
            CHECK_THAT(message, !Catch::Contains("[json.exception"));
        }
        auto edited = manifest;
        edited["board"][0]["owned_pixels"] = edited["board"][0]["owned_pixels"].get<int>() + 1;
        std::ofstream(dir / lut::kManifestName, std::ios::trunc) << edited.dump(2);
        CHECK_THAT(refusal(), Catch::Contains("board 0 owns"));
    }
    SECTION("a manifest whose other fields are not what the partition gives")
    {
        // Each of these is checked against the regenerated manifest, named by its path.
        const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> edits{
            {[](auto& m) { m["board"][1]["camera_ids"][0] = "someone-else"; }, "board[1].camera_ids[0]"},
            {[](auto& m) { m["board"][2]["partial_bytes_per_frame"] = 1; }, "board[2].partial_bytes_per_frame"},
            {[](auto& m) { m["board"][0]["lut_bytes"] = 12; }, "board[0].lut_bytes"},
            {[](auto& m) { m["board_lut_bytes_total"] = 0; }, "board_lut_bytes_total"},
            {[](auto& m) { m["border_traffic_bytes_per_frame"] = 5; }, "border_traffic_bytes_per_frame"},
            {[](auto& m) { m["uncovered_pixels"] = 99; }, "uncovered_pixels"},
            {[](auto& m) { m["source"]["blend"] = "nearest"; }, "source.blend"},
            {[](auto& m) { m["owner_rule"] = "slot1"; }, "owner_rule"},
            {[](auto& m) { m["note"] = "hand edit"; }, "note is not a field of the manifest"},
            {[](auto& m) { m.erase("partial_record_bytes"); }, "partial_record_bytes is missing"},
        };
        for (const auto& [edit, what] : edits) {
            auto edited = manifest;
            edit(edited);
            std::ofstream(dir / lut::kManifestName, std::ios::trunc) << edited.dump(2);
            INFO(what);
            CHECK_THAT(refusal(), Catch::Contains("partition.json") && Catch::Contains(what));
        }
        // The rig name and where the source LUT was are what the source cannot tell: taken as written.
        auto moved = manifest;
        moved["source"]["lut_file"] = "/elsewhere/ring.lut";
        std::ofstream(dir / lut::kManifestName, std::ios::trunc) << moved.dump(2);
        CHECK(lut::verifyPartition(dir, source));
    }
}

#ifdef CAMHEAD_LUT
namespace {

// camhead-lut with these arguments; through the emulator in a cross build.
test::CommandResult lutTool(const std::string& args)
{
    const std::string emulator = CAMHEAD_LUT_EMULATOR;
    return test::runCommand((emulator.empty() ? "" : emulator + " ") + test::shellQuote(CAMHEAD_LUT) + " " + args);
}

} // namespace

TEST_CASE("camhead-lut partition and verify --partition", "[lut][partition][cli]")
{
    Scratch scratch;
    const auto rigFile = (rigs / "ring8-imx219.json").string();
    const auto lutFile = (scratch.path / "ring8.lut").string();
    const auto dir = (scratch.path / "part").string();
    auto built = lutTool("build --rig " + rigFile + " --projection equirect --width 128 --height 64 "
                         "--blend feather --max-cameras 2 --out " + lutFile);
    INFO(built.output);
    REQUIRE(built.status == 0);

    auto run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 3 --out " + dir + " --json");
    INFO(run.output);
    REQUIRE(run.status == 0);
    const auto report = nlohmann::json::parse(run.output);
    CHECK(report["boards"] == 3);
    CHECK(report["border_traffic_bytes_per_frame"].get<std::uint64_t>() > 0);
    CHECK(fs::exists(fs::path(dir) / "board2.lut"));

    run = lutTool("verify --partition " + dir + " --json");
    INFO(run.output);
    CHECK(run.status == 0);
    CHECK(nlohmann::json::parse(run.output)["ok"] == true);
    run = lutTool("verify --partition " + dir + " --lut " + lutFile + " --rig " + rigFile);
    CHECK(run.status == 0);

    // An explicit assignment by camera id and index.
    const auto assign = (scratch.path / "assign.json").string();
    const auto ids = lut::readLutFile(lutFile);
    REQUIRE(ids);
    std::ofstream(assign) << R"({"boards": [[")" << ids->cameras[0].id << R"(", 1, 2, 3], [4, 5, 6, 7]]})";
    run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --assign " + assign +
                  " --out " + dir + "2");
    INFO(run.output);
    CHECK(run.status == 0);
    std::ofstream(assign, std::ios::trunc) << R"({"boards": [[0, 1, 2], [4, 5, 6, 7]]})";
    run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --assign " + assign +
                  " --out " + dir + "3");
    CHECK(run.status == 1);
    CHECK(run.output.find("camera 3") != std::string::npos);
    // Whatever is wrong in the file is exit 1 like a bad LUT or rig, named; the command line alone is 2.
    for (const auto& [text, what] : std::vector<std::pair<std::string, std::string>>{
             {R"({"boards": [[0, 1, 2, 3], [4, 5, 6, 7]], "board": 1})", "unknown key \"board\""},
             {R"({"boards": [[0, 1, 2, 3, 4, 5, 6, 7]]})", "assigns 1 boards, --boards says 2"},
             {R"({"boards": [[0, 1, 2, 3], [4, 5, 6, "nope"]]})", "no camera \"nope\""},
             {R"([0, 1])", "not a JSON object"}}) {
        std::ofstream(assign, std::ios::trunc) << text;
        run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --assign " + assign +
                      " --out " + dir + "4");
        INFO(text << "\n" << run.output);
        CHECK(run.status == 1);
        CHECK(run.output.find(what) != std::string::npos);
        CHECK(!fs::exists(dir + "4"));
    }

    // A tampered board: exit 1, named.
    auto bytes = readBytes(fs::path(dir) / "board1.lut");
    bytes[bytes.size() / 2] ^= 1;
    writeBytes(fs::path(dir) / "board1.lut", bytes);
    run = lutTool("verify --partition " + dir + " --json");
    CHECK(run.status == 1);
    CHECK(nlohmann::json::parse(run.output)["ok"] == false);

    // Inputs that are not what they claim: named, exit 1, never read to the cap or blocked on.
    {
        run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --out " + dir + "5");
        REQUIRE(run.status == 0);
        const fs::path odd = dir + "5";
        fs::remove(odd / "board0.lut");
        fs::create_symlink("/dev/zero", odd / "board0.lut");
        run = lutTool("verify --partition " + odd.string() + " --lut " + lutFile);
        CHECK(run.status == 1);
        CHECK(run.output.find("not a regular file") != std::string::npos);
        const auto manifestText = readBytes(odd / "partition.json");
        std::ofstream(odd / "partition.json", std::ios::trunc) << "{\"source\": ";
        run = lutTool("verify --partition " + odd.string());
        CHECK(run.status == 1);
        CHECK(run.output.find("partition.json: not valid JSON") != std::string::npos);
        writeBytes(odd / "partition.json", manifestText);
        fs::remove(odd / "board0.lut");
        run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --out " + dir + "5");
        REQUIRE(run.status == 0);
        auto manifest = nlohmann::json::parse(std::string(manifestText.begin(), manifestText.end()));
        manifest["rig"] = "another-rig";
        std::ofstream(odd / "partition.json", std::ios::trunc) << manifest.dump(2);
        CHECK(lutTool("verify --partition " + odd.string()).status == 0); // nothing to compare the name with
        run = lutTool("verify --partition " + odd.string() + " --rig " + rigFile);
        CHECK(run.status == 1);
        CHECK(run.output.find("rig \"another-rig\"") != std::string::npos);
        std::ofstream(assign, std::ios::trunc) << R"({"boards": [[0, 1, 2, 3], [4, 5, 6, 7, 7]]})";
        run = lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --assign " + assign +
                      " --out " + dir + "6");
        CHECK(run.status == 1);
        CHECK(run.output.find("is listed twice for board 1") != std::string::npos);
    }

    // Usage errors: exit 2.
    CHECK(lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --out " + dir).status == 2);
    CHECK(lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 0 --out " + dir).status == 2);
    CHECK(lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards x --out " + dir).status == 2);
    CHECK(lutTool("partition --rig " + rigFile + " --lut " + lutFile + " --boards 2 --bogus 1 --out " + dir).status == 2);
    CHECK(lutTool("verify --partition").status == 2);
    CHECK(lutTool("verify --partition " + dir + " extra.lut").status == 2);
    // A missing input: exit 1.
    CHECK(lutTool("partition --rig " + rigFile + " --lut /nonexistent.lut --boards 2 --out " + dir).status == 1);
    CHECK(lutTool("verify --partition /nonexistent-dir").status == 1);
    const auto help = lutTool("--help");
    CHECK(help.output.find("partition --rig") != std::string::npos);
    CHECK(help.output.find("verify --partition") != std::string::npos);
}
#endif
