// LUT format v2 (mesh): round trip, determinism, the decoder's positions against the camera
// model within the reported bound, the reader's refusals of hostile bytes, v1 still read.
#include "camhead/base/crc32.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/lut_mesh.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <unistd.h>

using namespace camhead;
using namespace camhead::lut;

namespace {

const std::filesystem::path meshRigs = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

struct Built {
    calib::Rig rig;
    Lut v1;
    MeshBuildResult mesh;
    std::vector<std::uint8_t> bytes;
};

Built buildBoth(const std::string& rigName, GridType type, int w, int h, BlendMode blend = BlendMode::gaussian,
                int threads = 2, const MeshOptions& meshOptions = {})
{
    auto rig = calib::loadRig(meshRigs / rigName, calib::RigFormat::camhead);
    REQUIRE(rig);
    auto grid = PanoramaGrid::create(PanoramaGrid::defaults(type, w, h));
    REQUIRE(grid);
    BuildOptions options;
    options.blend = blend;
    options.threads = threads;
    if (blend == BlendMode::gaussian)
        options.sigmaD = 200.0 * rig->cameras[0].width / 1640;
    auto v1 = buildLut(*rig, *grid, options);
    REQUIRE(v1);
    auto mesh = buildMeshLut(*rig, *grid, options, meshOptions, v1->lut);
    REQUIRE(mesh);
    auto bytes = serializeMeshLut(mesh->mesh);
    REQUIRE(bytes);
    return {std::move(*rig), std::move(v1->lut), std::move(*mesh), std::move(*bytes)};
}

std::uint32_t get32(const std::vector<std::uint8_t>& b, std::size_t at)
{
    return std::uint32_t(b[at]) | std::uint32_t(b[at + 1]) << 8 | std::uint32_t(b[at + 2]) << 16 |
           std::uint32_t(b[at + 3]) << 24;
}
void put32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        b[at + std::size_t(i)] = std::uint8_t(v >> (8 * i));
}
std::size_t headerOf(const std::vector<std::uint8_t>& b) { return b[6] | std::size_t(b[7]) << 8; }

// Rewrites the mesh and header CRCs after a deliberate edit, so the check behind them is reached.
void reseal(std::vector<std::uint8_t>& b)
{
    const std::size_t header = headerOf(b);
    put32(b, 28, crc32(std::span<const std::uint8_t>(b).subspan(header)));
    auto crc = crc32(std::span<const std::uint8_t>(b).subspan(0, 124));
    crc = crc32(std::span<const std::uint8_t>(b).subspan(128, header - 128), crc);
    put32(b, 124, crc);
}

// File offset of the first leaf record with a slot (the first leaf of each top-level tile).
std::size_t firstLeafWithSlots(const std::vector<std::uint8_t>& b, const MeshLut& mesh)
{
    const std::size_t header = headerOf(b);
    for (int t = 0; t < mesh.tilesX() * mesh.tilesY(); ++t) {
        std::size_t at = header + get32(b, header + 4 * std::size_t(t));
        while (b[at] == 1) // a split: its first child follows its header
            at += 8;
        if (b[at] == 0 && b[at + 1] > 0)
            return at;
    }
    FAIL("no top-level leaf with a slot");
    return 0;
}

std::string refusal(const std::vector<std::uint8_t>& b)
{
    auto parsed = parseMeshLut(b, "m.lut");
    REQUIRE_FALSE(parsed);
    CHECK(parsed.error().code() == Errc::parse);
    return parsed.error().message();
}

} // namespace

TEST_CASE("a v2 mesh LUT reads back to the same bytes and decodes to the same records", "[lut][mesh]")
{
    const auto b = buildBoth("ring8-imx219.json", GridType::cpd, 256, 128);
    auto parsed = parseMeshLut(b.bytes, "m.lut");
    REQUIRE(parsed);
    auto again = serializeMeshLut(*parsed);
    REQUIRE(again);
    CHECK(*again == b.bytes);
    CHECK(decodeMeshLut(*parsed).entries == decodeMeshLut(b.mesh.mesh).entries);
    // Cameras' pixels are the decoded records', not the header's.
    const Lut decoded = decodeMeshLut(*parsed);
    REQUIRE(decoded.cameras.size() == b.mesh.mesh.cameras.size());
    std::uint64_t used = 0;
    for (std::size_t c = 0; c < decoded.cameras.size(); ++c) {
        CHECK(decoded.cameras[c].pixels == b.mesh.mesh.cameras[c].pixels);
        used += decoded.cameras[c].pixels;
    }
    CHECK(used > 0);
    auto edited = b.bytes;
    put32(edited, 128 + 24, 12345); // camera 0's stored pixel count
    reseal(edited);
    auto parsedEdited = parseMeshLut(edited, "m.lut");
    REQUIRE(parsedEdited);
    CHECK(decodeMeshLut(*parsedEdited).cameras[0].pixels == decoded.cameras[0].pixels);
    // The decoded records are a valid v1 LUT (weights sum to 16384, positions on the sensors).
    auto v1Bytes = serializeLut(decodeMeshLut(*parsed));
    REQUIRE(v1Bytes);
    REQUIRE(parseLut(*v1Bytes, "decoded"));
    CHECK(b.mesh.stats.bytes == b.bytes.size());
    // Same bytes whatever the thread count.
    CHECK(buildBoth("ring8-imx219.json", GridType::cpd, 256, 128, BlendMode::gaussian, 1).bytes == b.bytes);
}

TEST_CASE("decoded mesh positions lie within the reported bound of the camera model", "[lut][mesh]")
{
    for (const auto& [name, blend] : {std::pair{"ring8-imx219.json", BlendMode::gaussian},
                                      std::pair{"hemisphere49-vga.json", BlendMode::feather},
                                      std::pair{"ring4-mixed-320.json", BlendMode::nearest}}) {
        INFO(name);
        const auto b = buildBoth(name, GridType::equirect, 256, 128, blend);
        const auto& stats = b.mesh.stats;
        CHECK(stats.failedPixels == 0);
        CHECK(stats.position.max <= MeshOptions{}.positionTolerance);
        CHECK(stats.position.p99 <= stats.position.max);
        CHECK(stats.position.mean <= stats.position.p99);
        const auto& mesh = b.mesh.mesh;
        const std::size_t k = std::size_t(mesh.k), n = std::size_t(mesh.grid.width) * std::size_t(mesh.grid.height) * k;
        std::vector<std::uint64_t> words(n);
        std::vector<std::int32_t> positions(2 * n);
        for (int ty = 0; ty < mesh.tilesY(); ++ty)
            for (int tx = 0; tx < mesh.tilesX(); ++tx)
                expandMeshTile(mesh, tx, ty, words.data(), positions.data());
        auto grid = PanoramaGrid::create(mesh.grid);
        REQUIRE(grid);
        double worst = 0;
        std::uint64_t used = 0, sameCameras = 0, covered = 0;
        for (int v = 0; v < grid->height(); ++v)
            for (int u = 0; u < grid->width(); ++u) {
                const std::size_t base = (std::size_t(v) * std::size_t(grid->width()) + std::size_t(u)) * k;
                std::uint32_t sum = 0;
                for (std::size_t s = 0; s < k; ++s) {
                    const auto c = Contribution::unpack(words[base + s]);
                    if (c.empty())
                        continue;
                    sum += c.weight;
                    const auto p = b.rig.cameras[c.camera].project(grid->direction(u, v));
                    REQUIRE(p);
                    const double x = positions[2 * (base + s)] / 1024.0, y = positions[2 * (base + s) + 1] / 1024.0;
                    worst = std::max(worst, std::hypot(x - p->x(), y - p->y()));
                    // The record is the mesh position rounded to 1/16 px.
                    CHECK(std::abs(c.sourceX() - x) <= 1.0 / 32);
                    CHECK(std::abs(c.sourceY() - y) <= 1.0 / 32);
                    ++used;
                }
                CHECK((sum == 0 || sum == Contribution::kWeightOne));
                covered += sum != 0;
                sameCameras += (sum != 0) == !b.v1.at(u, v, 0).empty() &&
                               (sum == 0 || Contribution::unpack(words[base]).camera == b.v1.at(u, v, 0).camera);
            }
        CHECK(used == stats.contributions);
        CHECK(worst <= stats.position.max);
        CHECK(worst > 0);
        // Coverage and the strongest camera follow v1 but for border pixels and, with feather's
        // kinked raw weight (the nearer of border and cone) smoothed by the cubic, where two of
        // the hemisphere's overlapping pinholes are nearly equal (97.4 % the same at 256x128).
        const double pixels = double(grid->width()) * double(grid->height());
        CHECK(double(sameCameras) / pixels > (blend == BlendMode::feather ? 0.97 : 0.99));
        CHECK(covered + stats.uncoveredPixels == std::uint64_t(pixels));
    }
}

TEST_CASE("pinhole rigs split mesh tiles where one mesh per tile is not enough", "[lut][mesh]")
{
    const auto b = buildBoth("hemisphere49-vga.json", GridType::equirect, 512, 256);
    const auto& bySize = b.mesh.stats.leavesBySize;
    CHECK(bySize[5] > 0);                    // 32 px leaves
    CHECK(bySize[2] + bySize[3] + bySize[4] > 0); // and smaller ones
    CHECK(b.mesh.stats.failedPixels == 0);
    CHECK(b.mesh.stats.position.max <= 1.0 / 32);
    REQUIRE(parseMeshLut(b.bytes, "m.lut"));
    // A split record's bytes 1..7 are reserved: refused when not zero.
    const std::size_t header = headerOf(b.bytes);
    std::size_t split = 0;
    for (int t = 0; t < b.mesh.mesh.tilesX() * b.mesh.mesh.tilesY() && !split; ++t)
        if (const std::size_t at = header + get32(b.bytes, header + 4 * std::size_t(t)); b.bytes[at] == 1)
            split = at;
    REQUIRE(split != 0);
    for (std::size_t i = 1; i < 8; ++i) {
        auto bad = b.bytes;
        bad[split + i] = 0x20;
        reseal(bad);
        CHECK(refusal(bad).find("split reserved bytes") != std::string::npos);
    }
}

TEST_CASE("the builder keeps every node within the reader's bound, coarse grids included", "[lut][mesh]")
{
    // Coarse panoramas put a leaf's nodes far from the pixels that use them; with no split
    // allowed (minimum tile = tile) such a leaf is kept: a node beyond a sensor size of its
    // sensor is stored unused, so the reader accepts what the builder writes.
    MeshOptions unsplit;
    unsplit.tile = unsplit.minTile = 16;
    for (const auto& name : {"hemisphere49-vga.json", "ring4-mixed-320.json", "ring8-imx219.json"})
        for (const auto& [w, h] : {std::pair{32, 16}, std::pair{64, 32}}) {
            INFO(name << " " << w << "x" << h);
            const auto b = buildBoth(name, GridType::equirect, w, h, BlendMode::feather, 2, unsplit);
            auto parsed = parseMeshLut(b.bytes, "m.lut");
            CHECK(parsed);
            if (!parsed)
                UNSCOPED_INFO(parsed.error().message());
        }
}

TEST_CASE("hostile v2 bytes are refused with a reason", "[lut][mesh]")
{
    const auto b = buildBoth("ring8-imx219.json", GridType::cpd, 128, 64);
    const auto& good = b.bytes;
    REQUIRE(parseMeshLut(good, "m.lut"));
    const std::size_t header = headerOf(good);
    SECTION("truncated anywhere")
    {
        for (std::size_t size : {std::size_t(0), std::size_t(5), std::size_t(127), header - 1, header + 3,
                                 good.size() - 1}) {
            INFO(size);
            CHECK(refusal(std::vector<std::uint8_t>(good.begin(), good.begin() + std::ptrdiff_t(size))).find("truncated") !=
                  std::string::npos);
        }
    }
    SECTION("CRCs")
    {
        auto bad = good;
        bad[header + 40] ^= 1;
        CHECK(refusal(bad).find("mesh CRC32 mismatch") != std::string::npos);
        bad = good;
        bad[20] ^= 1;
        CHECK(refusal(bad).find("header CRC32 mismatch") != std::string::npos);
    }
    SECTION("counts out of range")
    {
        auto bad = good;
        bad[16] = 5; // K
        reseal(bad);
        CHECK(refusal(bad).find("K = 5") != std::string::npos);
        bad = good;
        bad[20] = 24; // tile
        reseal(bad);
        CHECK(refusal(bad).find("tile size 24") != std::string::npos);
        bad = good;
        put32(bad, 8, 65535); // W x H x K x 8 beyond the 1 GiB a decode may allocate
        put32(bad, 12, 32768);
        reseal(bad);
        CHECK(refusal(bad).find("4096x2048 maximum") != std::string::npos);
        bad = good;
        put32(bad, 8, 8192); // 1 GiB at K = 4, within kMaxLutEntryBytes: beyond one stitcher's output
        put32(bad, 12, 4096);
        bad[16] = 4;
        reseal(bad);
        CHECK(refusal(bad).find("8192x4096 is larger than a v2 LUT's 4096x2048 maximum") != std::string::npos);
        bad = good;
        put32(bad, 8, 4097); // one column too wide
        reseal(bad);
        CHECK(refusal(bad).find("4097x64 is larger") != std::string::npos);
        bad = good;
        bad[17] = 0;
        CHECK(refusal(bad).find("camera count 0") != std::string::npos);
        // A camera the decoded u12.4 record cannot address (its positions wrap at 4096 px).
        bad = good;
        bad[128 + 20] = std::uint8_t(5000 & 0xff);
        bad[128 + 21] = std::uint8_t(5000 >> 8);
        reseal(bad);
        CHECK(refusal(bad).find("size 5000x1232 is not 1..4096") != std::string::npos);
        bad = good;
        bad[128 + 20] = 0x00; // exactly 4096 is addressable
        bad[128 + 21] = 0x10;
        reseal(bad);
        CHECK(parseMeshLut(bad, "m.lut"));
        bad = good;
        bad[128 + 30] = 1; // the camera record's reserved u16
        reseal(bad);
        CHECK(refusal(bad).find("reserved bytes at +30") != std::string::npos);
        bad = good;
        put32(bad, 112, get32(bad, 112) + 1); // leaf count
        reseal(bad);
        CHECK(refusal(bad).find("leaf count") != std::string::npos);
    }
    SECTION("records")
    {
        const std::size_t leaf = firstLeafWithSlots(good, b.mesh.mesh);
        auto bad = good;
        bad[leaf + 1] = 5;
        reseal(bad);
        CHECK(refusal(bad).find("5 slots") != std::string::npos);
        bad = good;
        bad[leaf + 2] = 9; // the ring has 8 cameras
        reseal(bad);
        CHECK(refusal(bad).find("beyond the camera table") != std::string::npos);
        bad = good;
        bad[leaf] = 7;
        reseal(bad);
        CHECK(refusal(bad).find("record kind 7") != std::string::npos);
        bad = good;
        bad[leaf + 8 + 2] = 0x7f; // node 0's x: +8191 px, far outside a 1640 px sensor
        bad[leaf + 8 + 11] = 0x40; // with a valid confidence
        reseal(bad);
        CHECK(refusal(bad).find("outside its sensor") != std::string::npos);
        // An unused node (confidence -32768) is interpolated with its neighbours: only the
        // builder's zeros are accepted.
        bad = good;
        bad[leaf + 8 + 10] = 0x00;
        bad[leaf + 8 + 11] = 0x80;
        REQUIRE((bad[leaf + 8] | bad[leaf + 9] | bad[leaf + 10]) != 0); // node 0's x as built
        reseal(bad);
        CHECK(refusal(bad).find("unused mesh node") != std::string::npos);
        for (int i = 0; i < 10; ++i)
            bad[leaf + 8 + std::size_t(i)] = 0;
        reseal(bad);
        CHECK(parseMeshLut(bad, "m.lut"));
        bad[leaf + 8 + 7] = 1; // weight
        reseal(bad);
        CHECK(refusal(bad).find("unused mesh node") != std::string::npos);
        bad = good;
        put32(bad, header + 4, get32(bad, header + 4) + 8); // tile 1's directory offset
        reseal(bad);
        CHECK(refusal(bad).find("directory offset") != std::string::npos);
        bad = good;
        bad.push_back(0);
        put32(bad, 24, get32(bad, 24) + 1); // body size covers it: a trailing byte after the records
        reseal(bad);
        CHECK(refusal(bad).find("trailing bytes") != std::string::npos);
    }
}

TEST_CASE("v1 files still read, and a v2 file reads as the records it decodes to", "[lut][mesh]")
{
    const auto b = buildBoth("ring8-imx219.json", GridType::cpd, 128, 64);
    CHECK(lutFileVersion(b.bytes) == 2);
    CHECK_FALSE(parseLut(b.bytes, "m.lut")); // the v1 reader names the version
    auto v1Bytes = serializeLut(b.v1);
    REQUIRE(v1Bytes);
    CHECK(lutFileVersion(*v1Bytes) == 1);
    char pattern[] = "/tmp/camhead-mesh-XXXXXX";
    REQUIRE(::mkdtemp(pattern));
    const std::filesystem::path dir = pattern;
    auto write = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
        std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                           std::streamsize(bytes.size()));
        return dir / name;
    };
    auto v1 = readAnyLutFile(write("v1.lut", *v1Bytes));
    REQUIRE(v1);
    CHECK(v1->entries == b.v1.entries);
    auto v2 = readAnyLutFile(write("v2.lut", b.bytes));
    REQUIRE(v2);
    CHECK(v2->entries == decodeMeshLut(b.mesh.mesh).entries);
    auto longer = b.bytes;
    longer.push_back(0);
    CHECK_FALSE(readAnyLutFile(write("long.lut", longer)));
    // The header is checked before the body is read: a huge declared body with a refused grid
    // names the grid; a declared body beyond the file is "truncated".
    auto huge = std::vector<std::uint8_t>(b.bytes.begin(), b.bytes.begin() + std::ptrdiff_t(headerOf(b.bytes)));
    put32(huge, 8, 8192);
    put32(huge, 12, 4096);
    put32(huge, 24, 0xfffffff0u);
    reseal(huge);
    auto refused = readAnyLutFile(write("huge.lut", huge));
    REQUIRE_FALSE(refused);
    CHECK(refused.error().message().find("4096x2048 maximum") != std::string::npos);
    auto shortBody = std::vector<std::uint8_t>(b.bytes.begin(), b.bytes.begin() + std::ptrdiff_t(headerOf(b.bytes)));
    put32(shortBody, 24, 0xfffffff0u);
    reseal(shortBody);
    refused = readAnyLutFile(write("short.lut", shortBody));
    REQUIRE_FALSE(refused);
    CHECK(refused.error().message().find("truncated") != std::string::npos);
    auto corrupt = b.bytes;
    corrupt[headerOf(corrupt) + 40] ^= 1;
    refused = readAnyLutFile(write("corrupt.lut", corrupt));
    REQUIRE_FALSE(refused);
    CHECK(refused.error().message().find("mesh CRC32 mismatch") != std::string::npos);
    CHECK(readAnyLutFile(write("again.lut", b.bytes))->cameras[0].pixels == v2->cameras[0].pixels);
    std::filesystem::remove_all(dir);
}

namespace {

// lut-format.md's decoder written again from the page, straight from the file's bytes (no
// library code but Contribution::pack): the reference an RTL decoder is held to.
struct PageDecoder {
    const std::vector<std::uint8_t>& b;
    std::size_t header = 0;
    int width = 0, height = 0, k = 0, blend = 0, tile = 0;
    std::uint32_t threshold = 0;
    std::vector<int> camW, camH, cone;
    std::vector<std::uint64_t> out;

    static std::int64_t le(const std::vector<std::uint8_t>& v, std::size_t at, int n)
    {
        std::int64_t x = 0;
        for (int i = n - 1; i >= 0; --i)
            x = x * 256 + v[at + std::size_t(i)];
        return x;
    }
    static std::int64_t signedLe(const std::vector<std::uint8_t>& v, std::size_t at, int n)
    {
        const std::int64_t x = le(v, at, n), half = std::int64_t(1) << (8 * n - 1);
        return x >= half ? x - 2 * half : x;
    }
    // round(16384 N / D), half away from zero, D > 0.
    static std::int64_t roundRatio(std::int64_t n, std::int64_t d)
    {
        const std::int64_t a = std::abs(16384 * n);
        const std::int64_t q = a / d, r = a % d;
        const std::int64_t m = 2 * r >= d ? q + 1 : q;
        return n < 0 ? -m : m;
    }
    static std::array<std::int64_t, 4> coefficients(int i, int n)
    {
        if (n == 0)
            return {16384, 0, 0, 0};
        const std::int64_t s = 3 * i, m = n;
        const std::int64_t c0 = roundRatio(-(s - m) * (s - 2 * m) * (s - 3 * m), 6 * m * m * m);
        const std::int64_t c2 = roundRatio(-s * (s - m) * (s - 3 * m), 2 * m * m * m);
        const std::int64_t c3 = roundRatio(s * (s - m) * (s - 2 * m), 6 * m * m * m);
        return {c0, 16384 - c0 - c2 - c3, c2, c3};
    }
    static std::int64_t floorShift14(std::int64_t v) // (v + 2^13) >> 14, floor
    {
        const std::int64_t t = v + 8192;
        return t >= 0 ? t / 16384 : -((-t + 16383) / 16384);
    }

    explicit PageDecoder(const std::vector<std::uint8_t>& bytes) : b(bytes)
    {
        header = std::size_t(le(b, 6, 2));
        width = int(le(b, 8, 4));
        height = int(le(b, 12, 4));
        k = b[16];
        blend = b[18];
        tile = b[20];
        threshold = std::uint32_t(le(b, 46, 2));
        for (int c = 0; c < b[17]; ++c) {
            camW.push_back(int(le(b, 128 + 32 * std::size_t(c) + 20, 2)));
            camH.push_back(int(le(b, 128 + 32 * std::size_t(c) + 22, 2)));
            cone.push_back(int(signedLe(b, 128 + 32 * std::size_t(c) + 28, 2)));
        }
        out.assign(std::size_t(width) * std::size_t(height) * std::size_t(k), Contribution().pack());
        const int tx = (width + tile - 1) / tile, ty = (height + tile - 1) / tile;
        for (int t = 0; t < tx * ty; ++t) {
            const int u0 = (t % tx) * tile, v0 = (t / tx) * tile;
            record(header + std::size_t(le(b, header + 4 * std::size_t(t), 4)), u0, v0, std::min(tile, width - u0),
                   std::min(tile, height - v0));
        }
    }

    std::size_t record(std::size_t at, int u0, int v0, int w, int h)
    {
        if (b[at] == 1) {
            const int lw = (w + 1) / 2, th = (h + 1) / 2;
            at += 8;
            at = record(at, u0, v0, lw, th);
            at = record(at, u0 + lw, v0, w - lw, th);
            at = record(at, u0, v0 + th, lw, h - th);
            return record(at, u0 + lw, v0 + th, w - lw, h - th);
        }
        const int slots = b[at + 1];
        const std::size_t nodes = at + 8;
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i)
                pixel(at, nodes, slots, i, j, w, h, std::size_t(v0 + j) * std::size_t(width) + std::size_t(u0 + i));
        return nodes + std::size_t(slots) * 16 * 12;
    }

    void pixel(std::size_t at, std::size_t nodes, int slots, int col, int row, int w, int h, std::size_t p)
    {
        const auto cu = coefficients(col, w - 1), cv = coefficients(row, h - 1);
        struct Slot {
            int slot, camera;
            std::int64_t x, y, gain, weight, conf;
        };
        std::vector<Slot> valid;
        for (int s = 0; s < slots; ++s) {
            std::array<std::int64_t, 5> q{};
            for (int ch = 0; ch < 5; ++ch) {
                std::int64_t column = 0;
                for (int a = 0; a < 4; ++a) {
                    std::int64_t along = 0;
                    for (int c = 0; c < 4; ++c) {
                        const std::size_t node = nodes + (std::size_t(s) * 16 + std::size_t(4 * a + c)) * 12;
                        const std::int64_t value = ch == 0 ? signedLe(b, node, 3)
                                                   : ch == 1 ? signedLe(b, node + 3, 3)
                                                   : ch == 2 ? le(b, node + 6, 2)
                                                   : ch == 3 ? le(b, node + 8, 2)
                                                             : signedLe(b, node + 10, 2);
                        along += cu[std::size_t(c)] * value;
                    }
                    column += cv[std::size_t(a)] * floorShift14(along);
                }
                q[std::size_t(ch)] = floorShift14(column);
            }
            const int camera = b[at + 2 + std::size_t(s)];
            if (q[4] > cone[std::size_t(camera)] && q[0] >= 0 && q[1] >= 0 &&
                q[0] <= (camW[std::size_t(camera)] - 1) * 1024 && q[1] <= (camH[std::size_t(camera)] - 1) * 1024)
                valid.push_back({s, camera, q[0], q[1], q[2], std::max<std::int64_t>(q[3], 0), q[4]});
        }
        if (valid.empty())
            return;
        std::stable_sort(valid.begin(), valid.end(), [](const Slot& x, const Slot& y) { return x.weight > y.weight; });
        std::size_t kept = blend == 0 ? 1 : std::min(valid.size(), std::size_t(k));
        std::int64_t n = 0, best = -32768;
        for (std::size_t j = 0; j < kept; ++j) {
            n += valid[j].weight;
            best = std::max(best, valid[j].conf);
        }
        std::vector<std::int64_t> wk(kept, 0);
        if (n == 0) {
            kept = 1;
            wk = {16384};
        } else {
            std::int64_t rest = 0;
            for (std::size_t j = 1; j < kept; ++j)
                rest += wk[j] = valid[j].weight * 16384 / n;
            wk[0] = 16384 - rest;
        }
        const bool range = blend == 2 && 2 * best < std::int64_t(threshold);
        std::size_t slot = 0;
        for (std::size_t j = 0; j < kept; ++j) {
            if (wk[j] == 0)
                continue;
            Contribution c;
            c.camera = std::uint8_t(valid[j].camera);
            c.x = std::uint16_t((valid[j].x + 32) / 64);
            c.y = std::uint16_t((valid[j].y + 32) / 64);
            c.gain = std::uint16_t(std::min<std::int64_t>((std::max<std::int64_t>(valid[j].gain, 0) + 8) / 16, 1023));
            c.weight = std::uint16_t(wk[j]);
            c.rangeTerm = range;
            out[p * std::size_t(k) + slot++] = c.pack();
        }
    }
};

} // namespace

TEST_CASE("the decoder is lut-format.md's arithmetic, written again from the page", "[lut][mesh]")
{
    for (const auto& [name, blend] : {std::pair{"ring8-imx219.json", BlendMode::gaussian},
                                      std::pair{"hemisphere49-vga.json", BlendMode::feather},
                                      std::pair{"ring4-mixed-320.json", BlendMode::nearest}}) {
        INFO(name);
        const auto b = buildBoth(name, GridType::equirect, 200, 100, blend); // edge tiles: 200 = 6 x 32 + 8
        const PageDecoder page(b.bytes);
        const auto decoded = decodeMeshLut(b.mesh.mesh);
        REQUIRE(page.out.size() == decoded.entries.size());
        std::size_t differ = 0;
        for (std::size_t i = 0; i < page.out.size(); ++i)
            differ += page.out[i] != decoded.entries[i];
        CHECK(differ == 0);
    }
}

TEST_CASE("the interpolation's widths are lut-format.md's: r_a s25, q s26, neither saturated", "[lut][mesh]")
{
    // Over every leaf edge 1..64 px: the coefficient range and the largest sum of |c|.
    std::int64_t lo = 0, hi = 0, growth = 0;
    for (int n = 0; n < 64; ++n)
        for (int i = 0; i <= n; ++i) {
            const auto c = PageDecoder::coefficients(i, n);
            std::int64_t sum = 0;
            for (const auto v : c) {
                lo = std::min(lo, v);
                hi = std::max(hi, v);
                sum += std::abs(v);
            }
            growth = std::max(growth, sum);
        }
    CHECK(lo == -5170);
    CHECK(hi == 17307);
    CHECK(growth == 26724);
    // Node channels are below 2^23 in magnitude; each pass grows them by growth / 2^14 at most.
    const std::int64_t node = (std::int64_t(1) << 23) - 1;
    const std::int64_t sum1 = growth * node + 8192, r = PageDecoder::floorShift14(sum1);
    const std::int64_t sum2 = growth * r + 8192, q = PageDecoder::floorShift14(sum2);
    CHECK(sum1 < (std::int64_t(1) << 38)); // 39 bits signed
    CHECK(r <= 13682688);
    CHECK(r < (std::int64_t(1) << 24)); // s25
    CHECK(r >= (std::int64_t(1) << 23)); // beyond s24: saturating there would change outputs
    CHECK(sum2 < (std::int64_t(1) << 39)); // 40 bits signed
    CHECK(q <= 22317881);
    CHECK(q < (std::int64_t(1) << 25)); // s26
}
