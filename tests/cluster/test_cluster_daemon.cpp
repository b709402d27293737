// camheadd as a head of several boards (docs/tile-link.md): ring8-imx219-320 at 64x32 over two
// emulated cluster boards of four cameras (emu-ring8-small's sensors) and a concentrator, each
// the unchanged camheadd on a Unix socket. A whole run; a cluster killed mid-stream and started
// again; board files and modes refused before streaming.
#include "../daemon/camheadd_run.hpp"
#include "golden_frames.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/lut/partition.hpp"

#include <cmath>
#include <fstream>

using namespace camhead;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path source = CAMHEAD_SOURCE_DIR;
const std::string scene = std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg";

void writeJson(const fs::path& file, const json& doc) { std::ofstream(file) << doc.dump(2) << "\n"; }

// DIR/partition (2 boards), DIR/cluster{0,1}/ (rig and board), DIR/concentrator/board.json.
struct Head {
    fs::path dir;
    std::string link;
    lut::Partition partition;
    lut::Lut whole; // the unpartitioned LUT
    explicit Head(const std::string& name, double bandwidth = 125e6) : dir(test::scratch(name))
    {
        link = "unix:" + (dir / "link.sock").string();
        const auto rigFile = source / "bsp/emu-ring8-small/ring8-imx219-320.json";
        auto rig = calib::loadRig(rigFile, calib::RigFormat::camhead);
        REQUIRE(rig);
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, 64, 32));
        REQUIRE(grid);
        lut::BuildOptions options;
        options.k = 2;
        options.sigmaR = 0;
        auto built = lut::buildLut(*rig, *grid, options);
        REQUIRE(built);
        auto part = lut::partitionLut(built->lut, lut::contiguousAssignment(8, 2));
        REQUIRE(part);
        REQUIRE(lut::writePartition(*part, built->lut, {rig->name, "/nonexistent.lut", 0}, dir / "partition"));
        partition = *part;
        whole = built->lut;
        const json rigDoc = test::readJson(rigFile);
        const json small = test::readJson(source / "bsp/emu-ring8-small/board.json");
        for (int c = 0; c < 2; ++c) {
            const auto folder = dir / ("cluster" + std::to_string(c));
            fs::create_directories(folder);
            json sub = rigDoc;
            sub["cameras"] = json::array();
            for (int i = 0; i < 4; ++i)
                sub["cameras"].push_back(rigDoc["cameras"][std::size_t(4 * c + i)]);
            writeJson(folder / "rig.json", sub);
            json board = small;
            board.erase("hdmi");
            board["name"] = "cluster" + std::to_string(c);
            board["rig"] = "rig.json";
            board["sensors"] = json::array();
            for (int i = 0; i < 4; ++i)
                board["sensors"].push_back(small["sensors"][std::size_t(i)]);
            board["role"] = "cluster";
            board["link"] = {{"concentrator", link}, {"board", c}, {"partition", "../partition"},
                             {"bandwidth_bytes_per_s", bandwidth}};
            writeJson(folder / "board.json", board);
        }
        fs::create_directories(dir / "concentrator");
        writeJson(dir / "concentrator/board.json",
                  {{"schema", "camhead-board/1"}, {"name", "concentrator"}, {"emulated", true},
                   {"design", "panohead"}, {"rig", rigFile.string()}, {"role", "concentrator"},
                   {"link", {{"listen", link}, {"clusters", 2}, {"partition", "../partition"},
                             {"bandwidth_bytes_per_s", bandwidth}, {"join_timeout_s", 30},
                             // No wall-time lateness here (ASan, qemu): losses are links closing.
                             {"late_min_s", 60}}},
                   {"memory", {{"emu_base", "0x10000000"}, {"emu_size", "0x1000000"}}}});
    }
    std::string concentrator(const std::string& frames, const std::string& more = "") const
    {
        return test::camheadd + " --board " + (dir / "concentrator").string() + " --frames " + frames + " " + more +
               " --output png:" + (dir / "pano").string() + " --snapshot-every 1 --stats-json " +
               (dir / "concentrator.json").string() + " > " + (dir / "concentrator.log").string() + " 2>&1";
    }
    std::string cluster(int c, const std::string& frames, const std::string& log, const std::string& more = "") const
    {
        return test::camheadd + " --board " + (dir / ("cluster" + std::to_string(c))).string() + " --scene " + scene +
               " --frames " + frames + " --size 32x16 --no-lut-cache " + more + " > " + (dir / log).string() +
               " 2>&1";
    }
    std::string png(int frame) const
    {
        char name[32];
        std::snprintf(name, sizeof name, "panorama-%04d.png", frame);
        return (dir / "pano" / name).string();
    }
};

std::size_t blackPixels(const std::string& png)
{
    auto image = image::readPng8(png);
    REQUIRE(image);
    std::size_t black = 0;
    for (std::size_t i = 0; i + 2 < image->samples.size(); i += 3)
        black += image->samples[i] == 0 && image->samples[i + 1] == 0 && image->samples[i + 2] == 0 ? 1 : 0;
    return black;
}

std::string text(const fs::path& file)
{
    std::ifstream in(file);
    return {std::istreambuf_iterator<char>(in), {}};
}

} // namespace

// Per camera (slot order), the exposure (us) of each frame in a --stats-json's series.
static std::vector<std::vector<double>> exposureSeries(const fs::path& stats)
{
    const auto doc = test::readJson(stats);
    std::vector<std::vector<double>> out;
    for (const auto& cam : doc["series"]["cameras"])
        out.push_back(cam["exposure_us"].get<std::vector<double>>());
    return out;
}

TEST_CASE("two cluster boards and a concentrator make the panorama a single board makes", "[cluster][daemon][run]")
{
    const Head head("cluster-head");
    fs::create_directories(head.dir / "pano");
    // Beside the head, the single virtual board of the same eight cameras (emu-ring8-small, the
    // rig the partition was cut from) writes the camera frames of its frame 3 (raw:DIR). Noise off
    // on every board: the emulated sensor's noise stream is seeded by its board slot, so cluster
    // 1's slots 0..3 would draw other noise than the single board's slots 4..7 (real sensors have
    // their own noise anyway). Exposure: --ae global on the single board; the clusters --ae
    // cluster, the concentrator's --ae global deciding over all eight cameras (exposure control
    // across boards), so every frame's exposure is the single board's. Cluster 0 once more
    // alone, with its own --ae global (no concentrator: its link stays down): it meters its four
    // cameras only and chooses another exposure (the seam the head would show without it).
    const auto single = head.dir / "single";
    const std::string singleRun = test::camheadd + " --board emu-ring8-small --scene " + scene +
                                  " --frames 3 --size 32x16 --no-lut-cache --no-noise --ae global --snapshot-every 3"
                                  " --output raw:" + single.string() + " --stats-json " +
                                  (head.dir / "single.json").string() + " > " + (head.dir / "single.log").string() +
                                  " 2>&1";
    const auto statsOf = [&](const std::string& name) { return (head.dir / (name + ".json")).string(); };
    const std::string alone = test::camheadd + " --board " + (head.dir / "cluster0").string() + " --scene " + scene +
                              " --frames 1 --size 32x16 --no-lut-cache --no-noise --ae global --tile-link unix:" +
                              (head.dir / "nobody.sock").string() + " --stats-json " + statsOf("alone") + " > " +
                              (head.dir / "alone.log").string() + " 2>&1";
    const auto r = test::runCommand(
        "(" + head.concentrator("3", "--ae global") + "; echo concentrator=$? > " + (head.dir / "code").string() +
        ") & " + head.cluster(0, "3", "c0.log", "--no-noise --ae cluster --stats-json " + statsOf("c0")) + " & " +
        head.cluster(1, "3", "c1.log", "--no-noise --ae cluster --stats-json " + statsOf("c1")) + " & " + singleRun +
        " & " + alone + " & wait");
    INFO(text(head.dir / "concentrator.log") + text(head.dir / "c0.log") + text(head.dir / "single.log"));
    CHECK(text(head.dir / "code") == "concentrator=0\n");
    const auto stats = test::readJson(head.dir / "concentrator.json");
    const auto& link = stats["tile_link"];
    CHECK(link["assembled"] == 3);
    CHECK(link["complete"] == 3);
    CHECK(link["losses"] == 0);
    CHECK(link["rejected_messages"] == 0);
    CHECK(link["output_bytes_per_frame"] == 64 * 32 * 3);
    CHECK(link["links"][0]["need_bytes_per_s"].get<double>() > 0);
    CHECK(link["exposure"]["decisions"].get<int>() >= 2);
    CHECK(link["exposure"]["decisions_without_some_board"] == 0);
    CHECK(fs::exists(head.png(3)));
    CHECK_THAT(text(head.dir / "c0.log"), Catch::Contains("cluster board 0 of 2"));
    // Every frame's exposure, camera by camera, is the single board's global AE over all eight.
    const auto want = exposureSeries(statsOf("single"));
    REQUIRE(want.size() == 8);
    REQUIRE(want[0].size() == 3);
    CHECK(want[0].back() != 10000.0); // the AE moved from the first exposure
    for (int c = 0; c < 2; ++c) {
        const auto got = exposureSeries(statsOf("c" + std::to_string(c)));
        REQUIRE(got.size() == 4);
        for (std::size_t i = 0; i < 4; ++i)
            CHECK(got[i] == want[4 * std::size_t(c) + i]);
        CHECK(test::readJson(statsOf("c" + std::to_string(c)))["tile_link"]["exposure"]["kept"] == 0);
    }
    const auto own = exposureSeries(statsOf("alone"));
    REQUIRE(own.size() == 4);
    CHECK(std::abs(own[0][0] / want[0][0] - 1) > 0.03); // its four cameras alone: another exposure
    // Panorama 3 (both clusters started at link frame 1: their frame 3) is, byte for byte, what the single
    // board's frames make through the unpartitioned LUT (the golden stitch: stitchPartitioned of
    // one board, equal to StitcherModel), every pixel: owned, border band and uncovered.
    test::RawFrames raw;
    REQUIRE(test::appendRawFrames(single / "frame-000003", raw));
    REQUIRE(raw.rgb48.size() == 8);
    for (const double us : raw.exposureUs)
        CHECK(us == raw.exposureUs[0]); // global: one exposure for all
    auto golden = test::goldenSingleBoard(head.whole, raw);
    REQUIRE(golden);
    auto assembled = image::readPng8(head.png(3));
    REQUIRE(assembled);
    REQUIRE(assembled->samples.size() == golden->size());
    std::size_t differ = 0, lit = 0;
    for (std::size_t i = 0; i < golden->size(); ++i) {
        differ += assembled->samples[i] != (*golden)[i] ? 1 : 0;
        lit += (*golden)[i] > 0 ? 1 : 0;
    }
    CHECK(differ == 0);
    CHECK(lit > golden->size() / 2); // the scene, not a black frame
    CHECK(blackPixels(head.png(1)) == blackPixels(head.png(3)));
}

TEST_CASE("a cluster killed mid-stream: the concentrator streams on with its region black", "[cluster][daemon][fault]")
{
    const Head head("cluster-kill");
    fs::create_directories(head.dir / "pano");
    // Cluster 1 is killed (SIGKILL) once panorama 2 is out; the concentrator is stopped
    // (SIGTERM) once the third panorama after the loss is out (its credit of 2 frames: at
    // least two without it). (A cluster coming back is
    // test_tile_link's: a restart costs a bring-up.)
    const auto until = [](const std::string& condition) { // 20 s at most: a failure ends, not hangs
        return "i=0; until " + condition + " || [ $i -ge 1000 ]; do sleep 0.02; i=$((i + 1)); done; ";
    };
    const std::string log = (head.dir / "concentrator.log").string();
    const auto r = test::runCommand(
        "(" + head.concentrator("inf") + ") & CONC=$!; " + head.cluster(0, "inf", "c0.log") + " & C0=$!; " +
        head.cluster(1, "inf", "c1.log") + " & C1=$!; " + until("[ -e " + head.png(2) + " ]") + "kill -9 $C1; " +
        until("grep -q 'cluster 1 link down before frame' " + log) +
        "N=$(grep -o 'link down before frame [0-9]*' " + log + " | grep -o '[0-9]*$'); " +
        until("[ -e " + (head.dir / "pano").string() + "/panorama-$(printf %04d $((N + 3))).png ]") +
        "kill -TERM $CONC; wait $CONC; echo concentrator=$?; kill $C0; wait");
    const auto logText = text(log);
    INFO(logText);
    CHECK_THAT(r.out, Catch::Contains("concentrator=4")); // stopped by SIGTERM
    const auto stats = test::readJson(head.dir / "concentrator.json");
    const auto& link = stats["tile_link"];
    CHECK(link["losses"] == 1);
    CHECK(link["returns"] == 0);
    CHECK(link["links"][1]["frames_without_it"].get<int>() >= 2);
    CHECK(link["links"][0]["frames_without_it"] == 0);
    CHECK(link["complete"].get<int>() >= 2); // before the kill
    CHECK(link["degraded"].get<int>() >= 2);
    // Logged once.
    std::size_t downs = 0, pos = 0;
    while ((pos = logText.find("cluster 1 link down", pos)) != std::string::npos) {
        ++downs;
        ++pos;
    }
    CHECK(downs == 1);
    // Frame 1 is whole; the last frames (those without cluster 1: it may have sent a frame or
    // two past the one its loss was logged before) black where cluster 1 owns pixels.
    const int last = link["assembled"].get<int>();
    REQUIRE(last >= 4);
    CHECK(blackPixels(head.png(last)) > blackPixels(head.png(1)));
    CHECK(blackPixels(head.png(last - 1)) == blackPixels(head.png(last)));
}

TEST_CASE("board files and modes a head refuses before streaming", "[cluster][daemon][refuse]")
{
    SECTION("a mode whose tiles do not fit the link: exit 2 with the need")
    {
        const Head head("cluster-slow", 1000.0); // 1 kB/s
        const auto r = test::runCommand(head.cluster(0, "2", "c0.log") + "; echo code=$?");
        const auto log = text(head.dir / "c0.log");
        INFO(log);
        CHECK_THAT(r.out, Catch::Contains("code=2"));
        CHECK_THAT(log, Catch::Contains("does not fit the link"));
        CHECK_THAT(log, Catch::Contains("MB/s of 0.001 MB/s"));
    }
    SECTION("bad role keys, each named by its JSON path")
    {
        const Head head("cluster-keys");
        const auto boardFile = head.dir / "cluster0/board.json";
        const json good = test::readJson(boardFile);
        const std::vector<std::pair<std::function<void(json&)>, std::string>> edits{
            {[](json& b) { b["role"] = "clustr"; }, "$.role: \"clustr\" is not a role"},
            {[](json& b) { b.erase("link"); }, "$.link"},
            {[](json& b) { b["link"]["concentrator"] = "udp:1"; }, "$.link.concentrator"},
            {[](json& b) { b["link"]["bandwidth_bytes_per_s"] = 0; }, "$.link.bandwidth_bytes_per_s"},
            {[](json& b) { b["link"]["partition"] = "nowhere"; }, "$.link.partition: no partition.json"},
            {[](json& b) { b["frame_sync"] = "ptp"; }, "$.frame_sync: an emulated board has no PTP hardware clock"},
            {[](json& b) { b["link"]["clusters"] = 2; }, "$.link"},
        };
        for (const auto& [edit, words] : edits) {
            json board = good;
            edit(board);
            writeJson(boardFile, board);
            const auto r = test::run("--board " + (head.dir / "cluster0").string() + " --frames 1");
            INFO(words << "\n" << r.out);
            CHECK(r.code == 2);
            CHECK_THAT(r.out, Catch::Contains(words));
        }
    }
    SECTION("--ae cluster anywhere but on a cluster board, or with --hdr pairs")
    {
        const Head head("cluster-ae-refused");
        for (const auto& [args, words] : std::vector<std::pair<std::string, std::string>>{
                 {"--board emu-ring8-small --frames 1 --ae cluster", "only a cluster board's"},
                 {"--board " + (head.dir / "concentrator").string() + " --frames 1 --ae cluster",
                  "--ae cluster is a cluster board's"},
                 {"--board " + (head.dir / "cluster0").string() + " --frames 1 --ae cluster --hdr pairs",
                  "HDR classes across boards are not supported yet"}}) {
            const auto r = test::run(args);
            INFO(args << "\n" << r.out);
            CHECK(r.code == 2);
            CHECK_THAT(r.out, Catch::Contains(words));
        }
    }
    SECTION("--tile-link on a single board")
    {
        const auto r = test::run("--board emu-ring8-small --frames 1 --tile-link unix:/nonexistent/x.sock");
        CHECK(r.code == 2);
        CHECK_THAT(r.out, Catch::Contains("is a single board"));
    }
}
