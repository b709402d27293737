// PTP on the boards of a head (docs/tile-link.md): the board file's "ptp" keys, the ptp4l and
// phc2sys config files the firmware writes, and the parser of pmc's TIME_STATUS_NP against
// pmc's output and hostile text. No PTP hardware here: nothing is run but the parser.
#include "camhead/board/board.hpp"
#include "camhead/cluster/ptp.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace camhead;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// pmc 3.1's answer (pmc -u -b 0 'GET TIME_STATUS_NP', as pmc(8)'s users see it).
const std::string kPmc = "sending: GET TIME_STATUS_NP\n"
                         "\t90e2ba.fffe.20c7f8-0 seq 0 RESPONSE MANAGEMENT TIME_STATUS_NP \n"
                         "\t\tmaster_offset              -310\n"
                         "\t\tingress_time               1361545089345029441\n"
                         "\t\tcumulativeScaledRateOffset +1.000000000\n"
                         "\t\tscaledLastGmPhaseChange    0\n"
                         "\t\tgmTimeBaseIndicator        0\n"
                         "\t\tlastGmPhaseChange          0x0000'0000000000000000.0000\n"
                         "\t\tgmPresent                  true\n"
                         "\t\tgmIdentity                 00a069.fffe.0b552d\n";

std::string replaced(std::string text, const std::string& from, const std::string& to)
{
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    return text.replace(at, from.size(), to);
}

// zcu104-ring8 (a real board) as a concentrator with frame_sync "ptp".
struct PtpBoard {
    fs::path dir = fs::temp_directory_path() / ("camhead-ptp-" + std::to_string(::getpid()));
    json doc;
    PtpBoard()
    {
        fs::create_directories(dir / "partition");
        std::ofstream(dir / "partition/partition.json") << "{}\n"; // only its presence is checked here
        std::ifstream in(fs::path(CAMHEAD_SOURCE_DIR) / "bsp/zcu104-ring8/board.json");
        doc = json::parse(in);
        doc["rig"] = (fs::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/ring8-imx219.json").string();
        doc["role"] = "concentrator";
        doc["frame_sync"] = "ptp";
        doc["link"] = {{"listen", "tcp:127.0.0.1:7000"}, {"clusters", 1}, {"partition", "partition"},
                       {"bandwidth_bytes_per_s", 1.25e9}};
        doc["ptp"] = {{"interface", "eth0"}, {"domain", 24}, {"clock", "master"}, {"log_sync_interval", -3},
                      {"max_offset_ns", 500}, {"config_dir", "ptp"}};
    }
    ~PtpBoard() { fs::remove_all(dir); }
    Result<board::Board> parse() const { return board::parseBoard(doc.dump(), dir / "board.json"); }
};

} // namespace

TEST_CASE("board files: frame_sync ptp and its ptp keys", "[cluster][ptp]")
{
    PtpBoard b;
    auto board = b.parse();
    INFO((board ? std::string() : board.error().describe()));
    REQUIRE(board);
    CHECK(board->frameSync == board::FrameSync::ptp);
    REQUIRE(board->ptp);
    CHECK(board->ptp->interface == "eth0");
    CHECK(board->ptp->domain == 24);
    CHECK(board->ptp->clock == board::PtpDesc::Clock::master);
    CHECK(board->ptp->logSyncInterval == -3);
    CHECK(board->ptp->maxOffsetNs == 500);
    CHECK(board->ptp->configDir == b.dir / "ptp");
    CHECK(board->ptp->hardwareTimestamps);

    const std::vector<std::pair<std::function<void(json&)>, std::string>> bad{
        {[](json& d) { d.erase("ptp"); }, "$.ptp"},
        {[](json& d) { d["frame_sync"] = "local"; }, "$.ptp: only with \"frame_sync\": \"ptp\""},
        {[](json& d) { d["ptp"]["interface"] = "eth0]\n[global"; }, "$.ptp.interface"},
        {[](json& d) { d["ptp"]["interface"] = "averyveryverylongname0"; }, "$.ptp.interface"},
        {[](json& d) { d["ptp"]["interface"] = "global"; }, "$.ptp.interface: \"global\" is a ptp4l section name"},
        {[](json& d) { d["ptp"]["interface"] = "unicast_master_table"; }, "$.ptp.interface"},
        {[](json& d) { d["ptp"]["config_dir"] = "ptp conf"; }, "$.ptp.config_dir: a path without blanks"},
        {[](json& d) { d["ptp"]["config_dir"] = "ptp\nrm -rf /"; }, "$.ptp.config_dir"},
        {[](json& d) { d["ptp"].erase("interface"); }, "$.ptp.interface"},
        {[](json& d) { d["ptp"]["domain"] = 128; }, "$.ptp.domain"},
        {[](json& d) { d["ptp"]["clock"] = "boss"; }, "$.ptp.clock: \"boss\" is not one of auto, master, slave"},
        {[](json& d) { d["ptp"]["transport"] = "UDP"; }, "$.ptp.transport"},
        {[](json& d) { d["ptp"]["delay_mechanism"] = "Auto"; }, "$.ptp.delay_mechanism"},
        {[](json& d) { d["ptp"]["time_stamping"] = "onestep"; }, "$.ptp.time_stamping"},
        {[](json& d) { d["ptp"]["log_sync_interval"] = 0.5; }, "$.ptp.log_sync_interval"},
        {[](json& d) { d["ptp"]["log_sync_interval"] = -8; }, "$.ptp.log_sync_interval"},
        {[](json& d) { d["ptp"]["max_offset_ns"] = 0; }, "$.ptp.max_offset_ns"},
        {[](json& d) { d["ptp"]["prio"] = 1; }, "$.ptp"},
        {[](json& d) { d.erase("role"); d.erase("link"); }, "\"ptp\" is for the boards of a head"},
    };
    for (const auto& [edit, words] : bad) {
        PtpBoard copy;
        edit(copy.doc);
        auto refused = copy.parse();
        INFO(words);
        REQUIRE(!refused);
        CHECK_THAT(refused.error().describe(), Catch::Contains(words));
    }
}

TEST_CASE("ptp4l and phc2sys config files the firmware writes", "[cluster][ptp]")
{
    PtpBoard b;
    auto board = b.parse();
    REQUIRE(board);
    const auto& ptp = *board->ptp;
    const auto conf = cluster::ptp4lConfig(ptp, "conc");
    // A board name is not checked by the board reader: a newline in it must not end the
    // header's comment and add options.
    const auto injected = cluster::ptp4lConfig(ptp, "x\n[global]\nfree_running 1\n#");
    CHECK(injected.find("\nfree_running") == std::string::npos);
    CHECK(injected.find("\n[global]") == injected.rfind("\n[global]")); // the file's own section only
    CHECK(cluster::phc2sysConfig(ptp, "a\rb\nc").find("\nc") == std::string::npos);
    CHECK_THAT(conf, Catch::Contains("[global]\ndomainNumber 24\npriority1 128\nslaveOnly 0\n"));
    CHECK_THAT(conf, Catch::Contains("time_stamping hardware\nnetwork_transport UDPv4\ndelay_mechanism E2E\n"));
    CHECK_THAT(conf, Catch::Contains("logSyncInterval -3\n[eth0]\nmasterOnly 1\n"));
    CHECK(cluster::phc2sysCommand(ptp).back() == "-rr"); // a master's system clock is the source
    CHECK_THAT(cluster::phc2sysConfig(ptp, "conc"), Catch::Contains("[global]\ndomainNumber 24\n"));
    CHECK(cluster::pmcTimeStatusCommand(ptp) ==
          std::vector<std::string>{"pmc", "-u", "-b", "0", "-d", "24", "GET TIME_STATUS_NP"});

    auto slave = ptp;
    slave.clock = board::PtpDesc::Clock::slave;
    slave.transport = board::PtpDesc::Transport::l2;
    slave.delay = board::PtpDesc::Delay::p2p;
    slave.hardwareTimestamps = false;
    const auto sconf = cluster::ptp4lConfig(slave, "c0");
    CHECK_THAT(sconf, Catch::Contains("slaveOnly 1\ntime_stamping software\nnetwork_transport L2\ndelay_mechanism P2P\n"));
    CHECK_THAT(sconf, Catch::Contains("[eth0]\nmasterOnly 0\n"));
    CHECK(cluster::phc2sysCommand(slave).back() == "-r");

    auto files = cluster::writePtpConfig(ptp, "conc");
    REQUIRE(files);
    std::ifstream in(files->ptp4l);
    CHECK(std::string(std::istreambuf_iterator<char>(in), {}) == conf);
    std::ifstream cmds(files->commands);
    const std::string commands(std::istreambuf_iterator<char>(cmds), {});
    CHECK_THAT(commands, Catch::Contains("ptp4l -f " + (b.dir / "ptp/ptp4l.conf").string() + "\n"));
    CHECK_THAT(commands, Catch::Contains("phc2sys -f " + (b.dir / "ptp/phc2sys.conf").string() + " -a -rr\n"));
}

TEST_CASE("pmc's TIME_STATUS_NP: the offset, and hostile output refused", "[cluster][ptp]")
{
    auto status = cluster::parseTimeStatus(kPmc);
    INFO((status ? std::string() : status.error().describe()));
    REQUIRE(status);
    CHECK(status->masterOffsetNs == -310);
    CHECK(status->ingressTimeNs == 1361545089345029441ull);
    CHECK(status->gmPresent);
    CHECK(status->gmIdentity == "00a069.fffe.0b552d");
    CHECK(cluster::parseTimeStatus(replaced(kPmc, "MANAGEMENT", "MANAGMENT"))); // older pmc's spelling

    board::PtpDesc ptp;
    ptp.clock = board::PtpDesc::Clock::slave;
    ptp.maxOffsetNs = 1000;
    CHECK(cluster::checkOffset(*status, ptp));
    auto far = *status;
    far.masterOffsetNs = 2400;
    auto beyond = cluster::checkOffset(far, ptp);
    REQUIRE(!beyond);
    CHECK(beyond.error().code() == Errc::mismatch);
    CHECK_THAT(beyond.error().describe(), Catch::Contains("PTP offset 2400 ns beyond the bound of 1000 ns"));
    far.masterOffsetNs = -2400;
    CHECK(!cluster::checkOffset(far, ptp));
    auto alone = *status;
    alone.gmPresent = false;
    CHECK(!cluster::checkOffset(alone, ptp)); // a slave with no master
    ptp.clock = board::PtpDesc::Clock::automatic;
    CHECK(!cluster::checkOffset(alone, ptp)); // an auto clock that became its own grandmaster runs free
    ptp.clock = board::PtpDesc::Clock::master;
    CHECK(cluster::checkOffset(alone, ptp)); // the grandmaster itself

    const std::vector<std::pair<std::string, std::string>> hostile{
        {"", "no TIME_STATUS_NP response"},
        {"sending: GET TIME_STATUS_NP\n", "no TIME_STATUS_NP response"}, // no ptp4l answered
        {replaced(kPmc, "\t\tgmIdentity                 00a069.fffe.0b552d\n", ""), "without gmIdentity"},
        {replaced(kPmc, "-310", "-31x0"), "master_offset \"-31x0\" is not an integer"},
        {replaced(kPmc, "-310", "-"), "is not an integer"},
        {replaced(kPmc, "-310", "99999999999999999999999"), "is not an integer"},
        {replaced(kPmc, "1361545089345029441", "-1"), "ingress_time"},
        {replaced(kPmc, "true", "maybe"), "gmPresent \"maybe\""},
        {replaced(kPmc, "00a069.fffe.0b552d", "00a069-fffe-0b552d"), "not a clock identity"},
        {replaced(kPmc, "00a069.fffe.0b552d", "zza069.fffe.0b552d"), "not a clock identity"},
        {kPmc + "\t\tmaster_offset 5\n", "master_offset twice"},
        {kPmc + kPmc.substr(28), "more than one TIME_STATUS_NP response"},
        {replaced(kPmc, "\t\tgmPresent                  true\n", "\t\tgmPresent\n"), "is not a field and its value"},
        {kPmc + std::string(70 * 1024, 'x'), "at most 64 KiB"},
        {std::string("\0\xff\x01RESPONSE", 11), "no TIME_STATUS_NP response"},
    };
    for (const auto& [text, words] : hostile) {
        auto refused = cluster::parseTimeStatus(text);
        INFO(words);
        REQUIRE(!refused);
        CHECK(refused.error().code() == Errc::parse);
        CHECK_THAT(refused.error().describe(), Catch::Contains(words));
    }
}

TEST_CASE("readTimeStatus runs pmc: its answer, a pmc that hangs, none at all", "[cluster][ptp]")
{
    // Stand-ins for pmc on PATH (the real one needs a running ptp4l): one prints the documented
    // answer and checks its arguments, one never answers.
    const auto dir = fs::temp_directory_path() / ("camhead-pmc-" + std::to_string(::getpid()));
    fs::create_directories(dir / "answers");
    fs::create_directories(dir / "hangs");
    {
        std::ofstream(dir / "answers/text") << kPmc;
        std::ofstream script(dir / "answers/pmc");
        script << "#!/bin/sh\n[ \"$*\" = \"-u -b 0 -d 7 GET TIME_STATUS_NP\" ] || { echo \"args: $*\"; exit 1; }\n"
               << "exec /bin/cat " << (dir / "answers/text").string() << "\n";
        std::ofstream hang(dir / "hangs/pmc");
        hang << "#!/bin/sh\nexec /bin/sleep 5\n";
    }
    fs::permissions(dir / "answers/pmc", fs::perms::owner_all);
    fs::permissions(dir / "hangs/pmc", fs::perms::owner_all);
    const std::string oldPath = std::getenv("PATH") ? std::getenv("PATH") : "";
    board::PtpDesc ptp;
    ptp.domain = 7;
    ::setenv("PATH", (dir / "answers").c_str(), 1);
    auto status = cluster::readTimeStatus(ptp, 2000);
    ::setenv("PATH", (dir / "hangs").c_str(), 1);
    const auto start = std::chrono::steady_clock::now();
    auto hung = cluster::readTimeStatus(ptp, 150);
    const auto waited = std::chrono::steady_clock::now() - start;
    ::setenv("PATH", (dir / "nowhere").c_str(), 1);
    auto none = cluster::readTimeStatus(ptp, 150);
    ::setenv("PATH", oldPath.c_str(), 1);
    fs::remove_all(dir);
    INFO((status ? std::string() : status.error().describe()));
    REQUIRE(status);
    CHECK(status->masterOffsetNs == -310);
    REQUIRE(!hung);
    CHECK(hung.error().code() == Errc::timeout);
    CHECK(waited < std::chrono::seconds(3)); // killed, not waited for (a hang guard, not a timing check)
    REQUIRE(!none);
    CHECK(none.error().code() == Errc::not_found);
}
