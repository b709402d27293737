// The tile link (docs/tile-link.md): a hemisphere49 partition over 7 boards at 128x64, the
// clusters' tiles (lut::stitchBoard) through real sockets and the concentrator's assembly,
// against lut::stitchPartitioned byte for byte; assembly order, a late and a missing cluster;
// hostile peers dropped and counted while a good cluster goes on.
#include "camhead/calib/rig_import.hpp"
#include "camhead/cluster/assembly.hpp"
#include "camhead/cluster/link.hpp"
#include "camhead/cluster/tile_link.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/lut/partition.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

using namespace camhead;
namespace fs = std::filesystem;

namespace {

constexpr int kBoards = 7;

struct Fixture {
    lut::Partition partition;
    cluster::PartitionInfo info;
    fs::path dir;
    int camW = 40, camH = 30;

    Fixture()
    {
        auto rig = calib::loadRig(fs::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/hemisphere49-vga.json",
                                  calib::RigFormat::camhead);
        REQUIRE(rig);
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, 128, 64));
        REQUIRE(grid);
        lut::BuildOptions options;
        options.blend = lut::BlendMode::feather;
        options.k = 2;
        options.sigmaR = 0;
        auto built = lut::buildLut(*rig, *grid, options);
        REQUIRE(built);
        auto part = lut::partitionLut(built->lut, lut::contiguousAssignment(49, kBoards));
        REQUIRE(part);
        partition = std::move(*part);
        dir = fs::temp_directory_path() / ("camhead-tile-link-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        REQUIRE(lut::writePartition(partition, built->lut, {"hemisphere49-vga", "/nonexistent.lut", 0}, dir));
        auto loaded = cluster::loadPartitionInfo(dir);
        REQUIRE(loaded);
        info = std::move(*loaded);
        // The LUT's source coordinates are for 640x480: frames of that size.
        camW = 640;
        camH = 480;
    }
    ~Fixture() { fs::remove_all(dir); }
};

Fixture& fixture()
{
    static Fixture f;
    return f;
}

// Frames of 12-bit codes for the 49 cameras (4 distinct ones, camera c takes (c + seed) % 4),
// different for each seed.
struct Frames {
    std::vector<std::vector<std::uint8_t>> bytes;
    std::vector<lut::SourceFrame> frames;
    Frames(int w, int h, std::uint32_t seed)
    {
        std::uint32_t state = seed * 2654435761u + 1;
        for (int c = 0; c < 4; ++c) {
            std::vector<std::uint8_t> b(std::size_t(w) * std::size_t(h) * 6);
            for (std::size_t i = 0; i < b.size(); i += 2) {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                const auto code = static_cast<std::uint16_t>(state % 4096);
                b[i] = static_cast<std::uint8_t>(code);
                b[i + 1] = static_cast<std::uint8_t>(code >> 8);
            }
            bytes.push_back(std::move(b));
        }
        for (std::size_t c = 0; c < 49; ++c)
            frames.push_back({w, h, std::uint32_t(w) * 6, bytes[(c + seed) % bytes.size()]});
    }
    std::vector<lut::SourceFrame> local(const lut::BoardPartition& board) const
    {
        std::vector<lut::SourceFrame> out;
        for (int c : board.cameras)
            out.push_back(frames[std::size_t(c)]);
        return out;
    }
};

lut::BoardTile tileOf(std::size_t b, const Frames& frames)
{
    auto& f = fixture();
    const auto& board = f.partition.boards[b];
    auto tile = lut::stitchBoard(board.lut, board.region, f.info.width, frames.local(board), {});
    REQUIRE(tile);
    return std::move(*tile);
}

cluster::Header tileHeader(cluster::Kind kind, std::size_t board, std::uint64_t frame)
{
    cluster::Header h;
    h.kind = kind;
    h.board = std::uint16_t(board);
    h.boards = kBoards;
    h.frame = frame;
    h.timestampNs = frame * 33'333'333;
    return h;
}

void feed(cluster::Assembler& a, std::size_t b, std::uint64_t frame, const lut::BoardTile& tile, bool owned = true,
          bool partials = true)
{
    if (partials)
        REQUIRE(a.accept(b, tileHeader(cluster::Kind::partials, b, frame), tile.partials));
    if (owned)
        REQUIRE(a.accept(b, tileHeader(cluster::Kind::owned, b, frame), tile.owned));
}

fs::path socketPath(const std::string& tag)
{
    return fs::temp_directory_path() / ("camhead-tl-" + tag + "-" + std::to_string(::getpid()) + ".sock");
}

cluster::Endpoint endpointFor(const fs::path& path)
{
    auto endpoint = cluster::parseEndpoint("unix:" + path.string());
    REQUIRE(endpoint);
    return *endpoint;
}

// Sends `bytes` on a new connection and polls the concentrator until the peer sees its link
// closed (a sync may come first after a valid hello): true when it did within 2 s.
bool droppedAfter(cluster::Concentrator& conc, const cluster::Endpoint& endpoint, const std::vector<std::uint8_t>& bytes)
{
    auto s = cluster::connectTo(endpoint);
    REQUIRE(s);
    REQUIRE(s->sendAll(bytes));
    for (int i = 0; i < 100; ++i) {
        conc.poll(20);
        std::uint8_t byte = 0;
        while (s->readable(0)) {
            const ssize_t n = ::recv(s->fd(), &byte, 1, MSG_DONTWAIT);
            if (n == 0)
                return true;
            if (n < 0)
                break;
        }
    }
    return false;
}

// A ClusterLink per board of the fixture's partition, each with its right hello.
std::vector<std::unique_ptr<cluster::ClusterLink>> clusterLinks(const cluster::Endpoint& endpoint,
                                                                std::uint32_t flags = 0)
{
    auto& f = fixture();
    std::vector<std::unique_ptr<cluster::ClusterLink>> links;
    for (std::size_t b = 0; b < kBoards; ++b) {
        cluster::Hello hello{f.info.calibrationHash, f.info.boards[b].lutEntriesCrc, 0, 33'333'333, flags};
        links.push_back(std::make_unique<cluster::ClusterLink>(endpoint, std::uint16_t(b), kBoards, hello));
    }
    return links;
}

} // namespace

TEST_CASE("tile-link messages: framing and what a receiver refuses", "[cluster][link]")
{
    const std::vector<std::uint8_t> payload{1, 2, 3, 4, 5};
    auto h = tileHeader(cluster::Kind::owned, 3, 17);
    auto bytes = cluster::encodeMessage(h, payload);
    REQUIRE(bytes.size() == cluster::kHeaderBytes + payload.size());
    auto header = cluster::decodeHeader(std::span<const std::uint8_t, cluster::kHeaderBytes>(bytes.data(), 40));
    REQUIRE(header);
    CHECK(header->board == 3);
    CHECK(header->frame == 17);
    CHECK(header->timestampNs == 17 * 33'333'333ull);
    CHECK(header->payloadBytes == 5);
    CHECK(cluster::checkPayload(*header, std::span(bytes).subspan(40)));
    auto corrupt = bytes;
    corrupt[41] ^= 1; // payload
    CHECK_FALSE(cluster::checkPayload(*header, std::span(corrupt).subspan(40)));
    corrupt = bytes;
    corrupt[0] ^= 1; // magic
    auto bad = cluster::decodeHeader(std::span<const std::uint8_t, 40>(corrupt.data(), 40));
    REQUIRE_FALSE(bad);
    CHECK_THAT(bad.error().message(), Catch::Contains("magic"));
    corrupt = bytes;
    corrupt[13] ^= 1; // frame number, header CRC no longer matches
    bad = cluster::decodeHeader(std::span<const std::uint8_t, 40>(corrupt.data(), 40));
    REQUIRE_FALSE(bad);
    CHECK_THAT(bad.error().message(), Catch::Contains("header CRC"));
    CHECK(cluster::parseEndpoint("tcp:127.0.0.1:7600"));
    CHECK(cluster::parseEndpoint("unix:/tmp/x.sock"));
    CHECK_FALSE(cluster::parseEndpoint("tcp:127.0.0.1:0"));
    CHECK_FALSE(cluster::parseEndpoint("tcp:example:80"));
    CHECK_FALSE(cluster::parseEndpoint("udp:1"));
}

TEST_CASE("the assembly equals stitchPartitioned; out-of-order tiles; a late and a returning cluster",
          "[cluster][assembly]")
{
    auto& f = fixture();
    const Frames one(f.camW, f.camH, 1), two(f.camW, f.camH, 2), three(f.camW, f.camH, 3);
    const auto golden = [&](const Frames& frames) {
        auto g = lut::stitchPartitioned(f.partition, frames.frames, {});
        REQUIRE(g);
        return *g;
    };
    cluster::Assembler a(f.info, {});
    for (std::size_t b = 0; b < kBoards; ++b)
        CHECK(a.join(b) == 1);
    REQUIRE(a.everyoneJoined());
    SECTION("every tile in, frame 2's before frame 1's, partials before owned")
    {
        for (std::size_t b = kBoards; b-- > 0;)
            feed(a, b, 2, tileOf(b, two));
        CHECK_FALSE(a.next()); // frame 1 not in yet
        for (std::size_t b = 0; b < kBoards; ++b) {
            feed(a, b, 1, tileOf(b, one), false, true);
            if (b + 1 < kBoards)
                feed(a, b, 1, tileOf(b, one), true, false);
        }
        CHECK_FALSE(a.next()); // board 6's owned pixels of frame 1 missing
        feed(a, 6, 1, tileOf(6, one), true, false);
        auto first = a.next();
        REQUIRE(first);
        CHECK(first->number == 1);
        CHECK(first->missing.empty());
        CHECK(first->rgb == golden(one));
        auto second = a.next();
        REQUIRE(second);
        CHECK(second->number == 2);
        CHECK(second->rgb == golden(two));
        CHECK_FALSE(a.next());
        CHECK(a.stats().complete == 2);
        CHECK(a.stats().maxPendingFrames == 2);
        // A tile sent twice is refused; one of a frame already out is late.
        feed(a, 0, 3, tileOf(0, three));
        CHECK_FALSE(a.accept(0, tileHeader(cluster::Kind::owned, 0, 3), tileOf(0, three).owned));
        CHECK(a.accept(1, tileHeader(cluster::Kind::owned, 1, 1), tileOf(1, one).owned));
        CHECK(a.stats().lateTiles == 1);
    }
    SECTION("board 3 late by two frames: frame 1 out without it, black where it owns; then it is back")
    {
        for (std::size_t b = 0; b < kBoards; ++b)
            if (b != 3) {
                feed(a, b, 1, tileOf(b, one));
                feed(a, b, 2, tileOf(b, two));
            }
        CHECK_FALSE(a.next()); // one frame late is waited for
        feed(a, 0, 3, tileOf(0, three));
        auto first = a.next();
        REQUIRE(first);
        CHECK(first->number == 1);
        CHECK(first->missing == std::vector<std::size_t>{3});
        const auto full = golden(one);
        std::size_t black = 0, same = 0;
        for (const auto p : f.info.boards[3].layout.owned)
            black += first->rgb[p * 3] == 0 && first->rgb[p * 3 + 1] == 0 && first->rgb[p * 3 + 2] == 0 ? 1 : 0;
        CHECK(black == f.info.boards[3].layout.owned.size());
        for (std::size_t b = 0; b < kBoards; ++b)
            if (b != 3)
                for (const auto p : f.info.boards[b].layout.owned)
                    same += std::equal(full.begin() + std::ptrdiff_t(p * 3), full.begin() + std::ptrdiff_t(p * 3 + 3),
                                       first->rgb.begin() + std::ptrdiff_t(p * 3))
                                ? 1
                                : 0;
        std::size_t others = 0;
        for (std::size_t b = 0; b < kBoards; ++b)
            others += b != 3 ? f.info.boards[b].layout.owned.size() : 0;
        CHECK(same == others);
        CHECK(a.stats().losses == 1);
        CHECK(a.stats().lostFrames[3] == 1);
        const auto events = a.takeEvents();
        REQUIRE(events.size() == 1);
        CHECK_THAT(events[0].second, Catch::Contains("cluster 3 is 2 frames late at frame 1"));
        // Frame 2 is not waited for (board 3 is lost): out now without it, no second loss.
        auto second = a.next();
        REQUIRE(second);
        CHECK(second->missing == std::vector<std::size_t>{3});
        CHECK(a.stats().losses == 1);
        // It sends frame 1 (late, discarded) and frame 3: back, and frame 3 is whole.
        feed(a, 3, 1, tileOf(3, one));
        CHECK(a.stats().lateTiles == 2);
        for (std::size_t b = 1; b < kBoards; ++b)
            feed(a, b, 3, tileOf(b, three));
        CHECK(a.stats().returns == 1);
        auto third = a.next();
        REQUIRE(third);
        CHECK(third->missing.empty());
        CHECK(third->rgb == golden(three));
    }
    SECTION("a hung cluster: expire() (the concentrator's wall-time rule) assembles without it, once")
    {
        for (std::size_t b = 0; b < kBoards; ++b)
            if (b != 4)
                feed(a, b, 1, tileOf(b, one));
        CHECK_FALSE(a.next()); // waits for board 4
        auto first = a.expire();
        REQUIRE(first);
        CHECK(first->missing == std::vector<std::size_t>{4});
        CHECK(a.stats().losses == 1);
        CHECK_FALSE(a.expire()); // nothing of frame 2 yet: nothing to assemble
        for (std::size_t b = 0; b < kBoards; ++b)
            if (b != 4)
                feed(a, b, 2, tileOf(b, two));
        auto second = a.next(); // board 4 is lost: not waited for
        REQUIRE(second);
        CHECK(second->missing == std::vector<std::size_t>{4});
        CHECK(a.stats().losses == 1);
    }
    SECTION("a link down: frames stop waiting for it at once")
    {
        a.leave(5);
        for (std::size_t b = 0; b < kBoards; ++b)
            if (b != 5)
                feed(a, b, 1, tileOf(b, one));
        auto first = a.next();
        REQUIRE(first);
        CHECK(first->missing == std::vector<std::size_t>{5});
        CHECK(a.stats().losses == 1);
        CHECK(a.join(5) == 2); // it returns with the next frame
        CHECK(a.stats().returns == 1);
    }
    SECTION("a tile of another size, a partial for another pixel, a frame far away")
    {
        auto tile = tileOf(2, one);
        auto shortTile = tile.owned;
        shortTile.pop_back();
        CHECK_FALSE(a.accept(2, tileHeader(cluster::Kind::owned, 2, 1), shortTile));
        auto moved = tile.partials;
        moved[0] ^= 1; // the first record's pixel index
        auto refused = a.accept(2, tileHeader(cluster::Kind::partials, 2, 1), moved);
        REQUIRE_FALSE(refused);
        CHECK_THAT(refused.error().message(), Catch::Contains("not its border pixel"));
        refused = a.accept(2, tileHeader(cluster::Kind::owned, 2, 1000), tile.owned);
        REQUIRE_FALSE(refused);
        CHECK_THAT(refused.error().message(), Catch::Contains("beyond its credit"));
        // The window is anchored to the assembly point (frame 1, credit 2: up to frame 6), so a
        // peer cannot ratchet it forward frame after frame.
        CHECK_FALSE(a.accept(2, tileHeader(cluster::Kind::owned, 2, 7), tile.owned));
        CHECK(a.pendingFrames() == 0); // nothing refused was kept
    }
}

TEST_CASE("seven clusters over a Unix socket: the concentrator's panoramas are stitchPartitioned's",
          "[cluster][link][socket]")
{
    auto& f = fixture();
    const auto path = socketPath("seven");
    const auto endpoint = endpointFor(path);
    auto conc = cluster::Concentrator::start(f.info, {}, {endpoint, 1e9, 2, 0.5});
    REQUIRE(conc);
    const Frames one(f.camW, f.camH, 11), two(f.camW, f.camH, 12), three(f.camW, f.camH, 13);
    std::vector<lut::BoardTile> tiles[3];
    for (std::size_t b = 0; b < kBoards; ++b) {
        tiles[0].push_back(tileOf(b, one));
        tiles[1].push_back(tileOf(b, two));
        tiles[2].push_back(tileOf(b, three));
    }
    std::atomic<bool> clustersOk{true};
    std::thread clusters([&] {
        auto links = clusterLinks(endpoint);
        std::vector<std::thread> opening; // each waits for its sync, sent when all seven said hello
        for (std::size_t b = 0; b < kBoards; ++b) {
            opening.emplace_back([&, b] {
                if (!links[b]->open(1))
                    clustersOk = false;
            });
        }
        for (auto& t : opening)
            t.join();
        for (std::uint64_t frame = 1; frame <= 3 && clustersOk; ++frame)
            for (std::size_t b = 0; b < kBoards; ++b)
                if (!links[b]->sendTile(frame, frame * 1000, tiles[frame - 1][b]))
                    clustersOk = false;
    });
    std::vector<cluster::Assembler::Frame> out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30); // a hang guard only
    while (out.size() < 3 && std::chrono::steady_clock::now() < deadline) {
        (*conc)->poll(50);
        while (auto frame = (*conc)->assembler().next())
            out.push_back(std::move(*frame));
        (*conc)->sendAcks();
    }
    clusters.join();
    CHECK(clustersOk);
    REQUIRE(out.size() == 3);
    const Frames* sources[3] = {&one, &two, &three};
    for (std::size_t i = 0; i < 3; ++i) {
        CHECK(out[i].number == i + 1);
        CHECK(out[i].missing.empty());
        auto g = lut::stitchPartitioned(f.partition, sources[i]->frames, {});
        REQUIRE(g);
        CHECK(out[i].rgb == *g);
    }
    CHECK((*conc)->rejected() == 0);
    CHECK((*conc)->linkNeed()[0] == Approx(double(f.info.tileBytes(0)) * 30.0).epsilon(1e-6));
    fs::remove(path);
}

TEST_CASE("hostile peers are dropped and counted; the concentrator goes on", "[cluster][link][socket]")
{
    auto& f = fixture();
    const auto path = socketPath("hostile");
    auto endpoint = cluster::parseEndpoint("unix:" + path.string());
    REQUIRE(endpoint);
    auto conc = cluster::Concentrator::start(f.info, {}, {*endpoint, 1e9, 2, 0.5});
    REQUIRE(conc);
    const auto hello = [&](std::size_t board, std::uint64_t hash) {
        cluster::Header h;
        h.kind = cluster::Kind::hello;
        h.board = std::uint16_t(board);
        h.boards = kBoards;
        return cluster::encodeMessage(
            h, cluster::encodeHello({hash, board < kBoards ? f.info.boards[board].lutEntriesCrc : 0, 0, 33'333'333}));
    };
    // Each peer: what it sends, and the words the drop's log line holds.
    const auto valid = hello(0, f.info.calibrationHash);
    auto badCrc = cluster::encodeMessage(tileHeader(cluster::Kind::owned, 0, 1), tileOf(0, Frames(f.camW, f.camH, 4)).owned);
    badCrc[cluster::kHeaderBytes + 7] ^= 0x40;
    std::vector<std::uint8_t> withCrc = valid;
    withCrc.insert(withCrc.end(), badCrc.begin(), badCrc.end());
    auto oversize = valid;
    {
        auto h = tileHeader(cluster::Kind::partials, 0, 1);
        auto m = cluster::encodeMessage(h, std::vector<std::uint8_t>(48, 0));
        oversize.insert(oversize.end(), m.begin(), m.end());
    }
    // A second hello on a connection (to take another board's place) is refused.
    auto twice = valid;
    {
        const auto again = hello(1, f.info.calibrationHash);
        twice.insert(twice.end(), again.begin(), again.end());
    }
    const std::vector<std::pair<std::vector<std::uint8_t>, std::string>> peers{
        {twice, "already board 0"},
        {std::vector<std::uint8_t>(40, 0x55), "bad magic"},
        {hello(9, f.info.calibrationHash), "board 9 is not in the partition"},
        {hello(1, f.info.calibrationHash ^ 1), "another calibration"},
        {cluster::encodeMessage(tileHeader(cluster::Kind::owned, 0, 1), {}), "before its hello"},
        {withCrc, "payload CRC mismatch"},
        {oversize, "expected " + std::to_string(f.info.boards[0].layout.border.size() * 24)},
    };
    std::uint64_t rejected = 0;
    for (const auto& [bytes, words] : peers) {
        CHECK(droppedAfter(**conc, *endpoint, bytes));
        CHECK((*conc)->rejected() == ++rejected);
        bool said = false;
        for (const auto& e : (*conc)->takeEvents())
            said = said || e.second.find(words) != std::string::npos;
        INFO(words);
        CHECK(said);
    }
    CHECK((*conc)->connections() == 0);
    // A second concentrator on the live path, or on a path that is a plain file, is refused.
    auto second = cluster::Concentrator::start(f.info, {}, {*endpoint, 1e9, 2, 0.5});
    REQUIRE_FALSE(second);
    CHECK_THAT(second.error().message(), Catch::Contains("another process listens there"));
    const auto plain = socketPath("plain-file");
    std::ofstream(plain) << "keep me";
    auto onFile = cluster::parseEndpoint("unix:" + plain.string());
    REQUIRE(onFile);
    auto third = cluster::Concentrator::start(f.info, {}, {*onFile, 1e9, 2, 0.5});
    REQUIRE_FALSE(third);
    CHECK_THAT(third.error().message(), Catch::Contains("not a socket"));
    CHECK(fs::file_size(plain) == 7);
    fs::remove(plain);
    fs::remove(path);
}

TEST_CASE("peers: a connection limit, a hello deadline, a silent board's slot taken over", "[cluster][link][socket]")
{
    auto& f = fixture();
    const auto path = socketPath("peers");
    const auto endpoint = endpointFor(path);
    cluster::ConcentratorConfig config{endpoint, 1e9, 2, 0.5};
    config.maxPeers = 3;
    config.helloDeadlineMs = 150;
    config.takeoverSilentMs = 100;
    config.ptpMaxOffsetNs = 1000;
    auto conc = cluster::Concentrator::start(f.info, {}, config);
    REQUIRE(conc);
    const auto closedByPeer = [&](cluster::Socket& s) { // polls the concentrator meanwhile
        for (int i = 0; i < 50; ++i) {
            (*conc)->poll(10);
            std::uint8_t byte = 0;
            while (s.readable(0)) {
                const ssize_t n = ::recv(s.fd(), &byte, 1, MSG_DONTWAIT);
                if (n == 0)
                    return true;
                if (n < 0)
                    break;
            }
        }
        return false;
    };
    const auto said = [&](const std::string& words) {
        bool found = false;
        for (const auto& e : (*conc)->takeEvents())
            found = found || e.second.find(words) != std::string::npos;
        return found;
    };
    // Three idle peers fill the limit; a fourth is closed at once (no fd, no buffer kept for it).
    std::vector<cluster::Socket> idle;
    for (int i = 0; i < 3; ++i) {
        auto s = cluster::connectTo(endpoint);
        REQUIRE(s);
        (*conc)->poll(10);
        idle.push_back(std::move(*s));
    }
    CHECK((*conc)->peers() == 3);
    CHECK((*conc)->connections() == 0); // none said hello
    auto fourth = cluster::connectTo(endpoint);
    REQUIRE(fourth);
    (*conc)->poll(20);
    CHECK((*conc)->refusedConnections() == 1);
    CHECK(said("connections open (the limit"));
    // None said hello: each is dropped at the deadline.
    for (auto& s : idle)
        CHECK(closedByPeer(s));
    CHECK((*conc)->peers() == 0);
    CHECK((*conc)->silentDropped() == 3);
    CHECK(said("no hello within 150 ms"));

    // A squatter says board 0's hello (it knows the partition) and nothing more.
    const auto helloWith = [&](std::uint32_t ptpOffset) {
        cluster::Header h;
        h.kind = cluster::Kind::hello;
        h.board = 0;
        h.boards = kBoards;
        return cluster::encodeMessage(h, cluster::encodeHello({f.info.calibrationHash, f.info.boards[0].lutEntriesCrc,
                                                               ptpOffset, 33'333'333}));
    };
    const auto hello0 = helloWith(cluster::encodePtpOffset(200)); // within the bound: not reported
    auto squatter = cluster::connectTo(endpoint);
    REQUIRE(squatter);
    REQUIRE(squatter->sendAll(hello0));
    (*conc)->poll(20);
    (*conc)->poll(20);
    CHECK((*conc)->connections() == 1);
    // The real board 0 at once: refused (the holder talked just now) ...
    auto early = cluster::connectTo(endpoint);
    REQUIRE(early);
    REQUIRE(early->sendAll(hello0));
    CHECK(closedByPeer(*early));
    CHECK(said("board 0 is already connected"));
    // ... once the holder has been silent 100 ms, its slot goes to the new hello.
    std::this_thread::sleep_for(std::chrono::milliseconds(120));
    // The real board's PTP offset (5 us) is beyond the concentrator's bound: reported, kept.
    auto real = cluster::connectTo(endpoint);
    REQUIRE(real);
    REQUIRE(real->sendAll(helloWith(cluster::encodePtpOffset(-5000))));
    CHECK(closedByPeer(*squatter));
    const auto events = (*conc)->takeEvents();
    std::string all;
    for (const auto& e : events)
        all += e.second + "\n";
    CHECK_THAT(all, Catch::Contains("its slot goes to the new one"));
    CHECK_THAT(all, Catch::Contains("cluster 0: PTP offset 5000 ns at its hello, beyond the bound of 1000 ns"));
    CHECK((*conc)->ptpBeyond() == 1);
    CHECK((*conc)->connections() == 1);
    CHECK((*conc)->silentDropped() == 4);
    CHECK(cluster::encodePtpOffset(std::int64_t(1) << 40) == 0xffffffffu); // saturated, flagged
    fs::remove(path);
}

TEST_CASE("late_min_s beyond the clusters' credit timeout: healthy links stay up while a hung one is judged",
          "[cluster][link][socket]")
{
    auto& f = fixture();
    const auto path = socketPath("heartbeat");
    const auto endpoint = endpointFor(path);
    // The lateness (0.45 s) is three times the clusters' credit timeout (150 ms): without the
    // heartbeat acks the six healthy clusters would drop their links waiting for frame 3.
    cluster::ConcentratorConfig config{endpoint, 1e9, 2, 0.45};
    config.heartbeatMs = 30;
    auto conc = cluster::Concentrator::start(f.info, {}, config);
    REQUIRE(conc);
    const Frames frames(f.camW, f.camH, 21);
    std::vector<lut::BoardTile> tiles;
    for (std::size_t b = 0; b < kBoards; ++b)
        tiles.push_back(tileOf(b, frames));
    std::atomic<int> failures{0};
    std::atomic<bool> stop{false};
    std::thread clusters([&] {
        auto links = clusterLinks(endpoint);
        std::vector<std::thread> threads;
        for (auto& link : links)
            link->creditTimeoutMs = 150;
        for (std::size_t b = 0; b < kBoards; ++b)
            threads.emplace_back([&, b] {
                // Board 6 hangs after frame 2 (its link open, nothing sent); the others send 6 frames.
                const std::uint64_t last = b == kBoards - 1 ? 2 : 6;
                for (std::uint64_t frame = 1; frame <= last; ++frame)
                    if (!links[b]->sendTile(frame, frame * 1000, tiles[b]))
                        ++failures;
            });
        for (auto& t : threads)
            t.join();
        while (!stop)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
    });
    std::vector<cluster::Assembler::Frame> out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20); // a hang guard only
    while (out.size() < 4 && std::chrono::steady_clock::now() < deadline) {
        (*conc)->poll(10);
        while (auto frame = (*conc)->nextFrame())
            out.push_back(std::move(*frame));
        (*conc)->sendAcks();
    }
    stop = true;
    clusters.join();
    CHECK(failures == 0); // no healthy link timed out
    REQUIRE(out.size() == 4);
    CHECK(out[1].missing.empty());
    CHECK(out[2].missing == std::vector<std::size_t>{kBoards - 1}); // frame 3: expired without board 6
    CHECK((*conc)->assembler().stats().losses == 1);
    CHECK((*conc)->connections() == kBoards);
    fs::remove(path);
}

TEST_CASE("a board LUT file changed after the partition is refused (the hello's CRC is the file's)", "[cluster][link]")
{
    auto& f = fixture();
    const auto dir = fs::temp_directory_path() / ("camhead-tile-link-changed-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::copy(f.dir, dir);
    // A valid LUT file (its own CRCs right) whose entries are not the ones the manifest records.
    auto lut = lut::readLutFile(dir / lut::boardLutName(3));
    REQUIRE(lut);
    bool changed = false;
    for (auto& word : lut->entries) {
        auto c = lut::Contribution::unpack(word);
        if (!c.empty() && c.gain > 0 && c.gain < lut::Contribution::kMaxGain) {
            ++c.gain;
            word = c.pack();
            changed = true;
            break;
        }
    }
    REQUIRE(changed);
    auto bytes = lut::serializeLut(*lut);
    REQUIRE(bytes);
    std::ofstream(dir / lut::boardLutName(3), std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes->data()), std::streamsize(bytes->size()));
    auto loaded = cluster::loadPartitionInfo(dir);
    REQUIRE_FALSE(loaded);
    CHECK_THAT(loaded.error().message(), Catch::Contains("is not the manifest's"));
    CHECK_THAT(loaded.error().message(), Catch::Contains(lut::boardLutName(3)));
    fs::remove_all(dir);
}

namespace {

// Board b's statistics of a frame: every camera up, its mean `mean`.
cluster::StatsReport statsOf(std::size_t board, double mean)
{
    cluster::StatsReport r;
    r.controlDelay = 2;
    for (std::size_t c = 0; c < fixture().info.boards[board].cameras; ++c) {
        cluster::CameraStats st;
        st.up = st.valid = true;
        st.mean = mean;
        st.histogram[std::size_t(mean) / 16] = 1000;
        st.exposureUs = 10000;
        st.gain = 1;
        r.cameras.push_back(st);
    }
    return r;
}

cluster::Header v2(cluster::Kind kind, std::size_t board, std::uint64_t frame)
{
    cluster::Header h = tileHeader(kind, board, frame);
    h.version = cluster::kVersion;
    return h;
}

} // namespace

TEST_CASE("exposure across boards: every board's statistics pooled into one decision; faults", "[cluster][link][ae]")
{
    auto& f = fixture();
    const auto path = socketPath("ae");
    const auto endpoint = endpointFor(path);
    auto conc = cluster::Concentrator::start(f.info, {}, {endpoint, 1e9, 2, 0.2});
    REQUIRE(conc);
    // A "global" decision: one exposure for every camera from the mean over every camera that
    // reported (the daemon's is its --ae controller); which boards reported, per frame.
    std::map<std::uint64_t, std::vector<bool>> reported;
    (*conc)->setExposureDecider([&](std::uint64_t frame, const std::vector<std::optional<cluster::StatsReport>>& boards) {
        double sum = 0, n = 0;
        for (std::size_t b = 0; b < boards.size(); ++b) {
            reported[frame].push_back(boards[b].has_value());
            if (boards[b])
                for (const auto& c : boards[b]->cameras) {
                    sum += c.mean;
                    ++n;
                }
        }
        std::vector<std::vector<cluster::ExposureCommand>> out(boards.size());
        for (std::size_t b = 0; b < boards.size(); ++b)
            out[b].assign(f.info.boards[b].cameras, cluster::ExposureCommand{100.0 * sum / n, 1.5});
        return out;
    });
    auto links = clusterLinks(endpoint, cluster::kHelloSendsStats);
    std::vector<std::optional<std::vector<cluster::ExposureCommand>>> answers(kBoards);
    std::vector<std::string> errors(kBoards);
    std::atomic<int> done{0};
    // Frame 1 from every board (mean 100 + 10 b: pooled 130); frame 2 from all but board 6.
    const auto exchange = [&](std::uint64_t frame, std::size_t skip) {
        std::vector<std::thread> threads;
        done = 0;
        for (std::size_t b = 0; b < kBoards; ++b) {
            answers[b].reset();
            if (b == skip)
                continue;
            threads.emplace_back([&, b] {
                auto a = links[b]->exchangeStats(frame, statsOf(b, 100.0 + 10.0 * double(b)), 20000);
                if (a)
                    answers[b] = *a;
                else
                    errors[b] = a.error().message();
                ++done;
            });
        }
        const int want = int(threads.size());
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20); // a hang guard only
        while (done < want && std::chrono::steady_clock::now() < deadline) {
            (*conc)->poll(20);
            (*conc)->sendAcks();
        }
        for (auto& t : threads)
            t.join();
    };
    exchange(1, kBoards);
    for (std::size_t b = 0; b < kBoards; ++b) {
        INFO(b << ": " << errors[b]);
        REQUIRE(answers[b]);
        REQUIRE(answers[b]->size() == f.info.boards[b].cameras);
        CHECK((*answers[b])[0] == cluster::ExposureCommand{13000.0, 1.5}); // pooled over all seven
    }
    CHECK(reported[1] == std::vector<bool>(kBoards, true));
    CHECK((*conc)->exposureDecisions() == 1);
    // Board 6 says nothing for frame 2: after the lateness (0.2 s) the others are answered
    // from the six that reported (pooled mean 125), and it is said once.
    exchange(2, 6);
    for (std::size_t b = 0; b < 6; ++b) {
        REQUIRE(answers[b]);
        CHECK((*answers[b])[0].exposureUs == Approx(12500.0));
    }
    CHECK(reported[2] == std::vector<bool>{true, true, true, true, true, true, false});
    CHECK((*conc)->exposureDecisionsPartial() == 1);
    bool said = false;
    for (const auto& e : (*conc)->takeEvents())
        said = said || e.second.find("cluster 6: no statistics for frame 2") != std::string::npos;
    CHECK(said);
    // Its late statistics of frame 2 get the decision made without them.
    std::thread late([&] { answers[6] = links[6]->exchangeStats(2, statsOf(6, 160), 20000).value_or(std::vector<cluster::ExposureCommand>{}); });
    for (int i = 0; i < 100 && !answers[6]; ++i)
        (*conc)->poll(20);
    late.join();
    REQUIRE(answers[6]);
    REQUIRE_FALSE(answers[6]->empty());
    CHECK((*answers[6])[0].exposureUs == Approx(12500.0));
    // Still silent for frame 3: not waited for again (it missed a decision), not said again.
    exchange(3, 6);
    REQUIRE(answers[0]);
    CHECK((*answers[0])[0].exposureUs == Approx(12500.0));
    CHECK((*conc)->exposureDecisionsPartial() == 2);
    for (const auto& e : (*conc)->takeEvents())
        CHECK(e.second.find("no statistics") == std::string::npos);
    CHECK((*conc)->rejected() == 0);
    for (auto& l : links)
        l->close();
    for (int i = 0; i < 10; ++i)
        (*conc)->poll(10);
    (void)(*conc)->takeEvents();

    // Malformed or unannounced statistics: a protocol error on that link (dropped, counted,
    // logged with the reason); the concentrator goes on.
    const auto hello = [&](std::uint32_t flags) {
        cluster::Header h = v2(cluster::Kind::hello, 0, 0);
        return cluster::encodeMessage(
            h, cluster::encodeHello({f.info.calibrationHash, f.info.boards[0].lutEntriesCrc, 0, 33'333'333, flags}));
    };
    const auto then = [](std::vector<std::uint8_t> first, const std::vector<std::uint8_t>& second) {
        first.insert(first.end(), second.begin(), second.end());
        return first;
    };
    const auto stats = [&](std::uint64_t frame, std::vector<std::uint8_t> payload, std::uint16_t version = 2) {
        auto h = v2(cluster::Kind::stats, 0, frame);
        h.version = version;
        return cluster::encodeMessage(h, payload);
    };
    const auto good = cluster::encodeStats(statsOf(0, 100));
    auto nan = good, flags = good, count = good, oversize = good;
    const double notANumber = std::nan("");
    std::memcpy(nan.data() + cluster::kStatsHeadBytes + 4, &notANumber, 8);
    flags[cluster::kStatsHeadBytes] = 0x04;
    count[4] ^= 1;
    oversize.push_back(0);
    const std::size_t size = cluster::kStatsHeadBytes + cluster::kCameraStatsBytes * f.info.boards[0].cameras;
    const std::vector<std::pair<std::vector<std::uint8_t>, std::string>> peers{
        {then(hello(cluster::kHelloSendsStats), stats(3, oversize)), "expected " + std::to_string(size)},
        {then(hello(cluster::kHelloSendsStats), stats(3, nan)), "mean code nan is not in 0..1023"},
        {then(hello(cluster::kHelloSendsStats), stats(3, flags)), "bad flags"},
        {then(hello(cluster::kHelloSendsStats), stats(3, count)), "the board has"},
        {then(hello(cluster::kHelloSendsStats), stats(3, good, 1)), "in protocol version 1"},
        {then(hello(cluster::kHelloSendsStats), stats(500, good)), "beyond the credit"},
        {then(hello(0), stats(3, good)), "did not announce them"},
        {then(hello(0x80), {}), "unknown flags"},
    };
    std::uint64_t rejected = 0;
    for (const auto& [bytes, words] : peers) {
        INFO(words);
        CHECK(droppedAfter(**conc, endpoint, bytes));
        CHECK((*conc)->rejected() == ++rejected);
        bool found = false;
        for (const auto& e : (*conc)->takeEvents())
            found = found || e.second.find(words) != std::string::npos;
        CHECK(found);
    }
    fs::remove(path);
}

TEST_CASE("exposure across boards, the cluster's end: a malformed answer is a protocol error, the link reopens",
          "[cluster][link][ae]")
{
    auto& f = fixture();
    const auto path = socketPath("ae-cluster");
    const auto endpoint = endpointFor(path);
    auto listener = cluster::listenOn(endpoint);
    REQUIRE(listener);
    const std::size_t cameras = f.info.boards[0].cameras;
    // A concentrator of one board: sync at frame 1, then one answer per connection.
    // (payload, frames beyond the one answered)
    std::vector<std::pair<std::vector<std::uint8_t>, std::uint64_t>> answers{
        {cluster::encodeExposure(std::vector<cluster::ExposureCommand>(cameras + 1, {5000, 1})), 0}, // another count
        {cluster::encodeExposure(std::vector<cluster::ExposureCommand>(cameras, {-1, 1})), 0},       // out of range
        {cluster::encodeExposure(std::vector<cluster::ExposureCommand>(cameras, {5000, 2})), 5},     // a frame not reported
        {cluster::encodeExposure(std::vector<cluster::ExposureCommand>(cameras, {5000, 2})), 0},     // good
    };
    std::atomic<bool> served{true};
    std::thread concentrator([&] {
        for (const auto& [answer, ahead] : answers) {
            auto peer = cluster::acceptFrom(*listener);
            for (int i = 0; i < 200 && !peer; ++i) {
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
                peer = cluster::acceptFrom(*listener);
            }
            if (!peer) {
                served = false;
                return;
            }
            auto hello = peer->receiveMessage(5000, 64);
            cluster::Header sync;
            sync.kind = cluster::Kind::sync;
            sync.board = 0xffff;
            sync.boards = kBoards;
            sync.frame = 1;
            std::vector<std::uint8_t> window(cluster::kSyncBytes, 0);
            window[0] = 2;
            auto stats = hello && peer->sendAll(cluster::encodeMessage(sync, window))
                             ? peer->receiveMessage(5000, 1 << 20)
                             : decltype(peer->receiveMessage(0, 0))(fail(Errc::io, "no hello"));
            if (!stats || stats->first.kind != cluster::Kind::stats) {
                served = false;
                return;
            }
            cluster::Header e;
            e.kind = cluster::Kind::exposure;
            e.board = 0xffff;
            e.boards = kBoards;
            e.frame = stats->first.frame + 1 + ahead;
            (void)peer->sendAll(cluster::encodeMessage(e, answer));
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    });
    cluster::ClusterLink link(endpoint, 0, kBoards,
                              {f.info.calibrationHash, f.info.boards[0].lutEntriesCrc, 0, 33'333'333,
                               cluster::kHelloSendsStats});
    auto first = link.exchangeStats(1, statsOf(0, 100), 5000);
    REQUIRE_FALSE(first);
    CHECK_THAT(first.error().message(), Catch::Contains("exposure payload of " + std::to_string(8 + 16 * (cameras + 1)) + " bytes"));
    CHECK_FALSE(link.connected());
    auto second = link.exchangeStats(2, statsOf(0, 100), 5000);
    REQUIRE_FALSE(second);
    CHECK_THAT(second.error().message(), Catch::Contains("out of range"));
    // An answer for a frame whose statistics were not sent would outrank every later one.
    auto ahead = link.exchangeStats(3, statsOf(0, 100), 5000);
    REQUIRE_FALSE(ahead);
    CHECK_THAT(ahead.error().message(), Catch::Contains("statistics were sent through frame"));
    auto third = link.exchangeStats(4, statsOf(0, 100), 5000);
    REQUIRE(third);
    CHECK(*third == std::vector<cluster::ExposureCommand>(cameras, {5000, 2}));
    concentrator.join();
    CHECK(served);
    // The concentrator gone: an error at once (the caller keeps its last exposure).
    auto gone = link.exchangeStats(5, statsOf(0, 100), 5000);
    CHECK_FALSE(gone);
    fs::remove(path);
}
