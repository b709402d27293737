// camheadd end to end on emu-ring8: faults, bad config and board files, SIGTERM, the control socket, y4m, stats.
#include "camheadd_run.hpp"

#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <fstream>
#include <signal.h>
#include <sstream>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using Json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

using namespace camhead::test;
// Small and noiseless: the emulation cost is the sensors', so few frames.
const std::string quick = " --board emu-ring8 --size 64x32 --no-noise";

std::size_t occurrences(const std::string& text, const std::string& what)
{
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

} // namespace

TEST_CASE("camheadd: bad flags and config files are usage errors naming the key")
{
    const auto dir = scratch("config");
    auto write = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        return (dir / name).string();
    };
    auto r = run("--board emu-ring8 --frames lots");
    CHECK(r.code == 2);
    CHECK(r.out.find("--frames") != std::string::npos);
    r = run("--board emu-ring8 --bogus");
    CHECK(r.code == 2);
    CHECK(r.out.find("'--bogus'") != std::string::npos);
    r = run("--config " + write("unknown.json", R"({"board": "emu-ring8", "colour": "red"})"));
    CHECK(r.code == 2);
    CHECK(r.out.find("key 'colour'") != std::string::npos);
    r = run("--config " + write("badvalue.json", R"({"board": "emu-ring8", "size": "huge"})"));
    CHECK(r.code == 2);
    CHECK(r.out.find("key 'size'") != std::string::npos);
    r = run("--config " + write("badtype.json", R"({"board": "emu-ring8", "log-json": "yes"})"));
    CHECK(r.code == 2);
    CHECK(r.out.find("key 'log-json'") != std::string::npos);
    r = run("--config " + write("broken.json", R"({"board": )"));
    CHECK(r.code == 2);
    CHECK(r.out.find("broken.json: not valid JSON") != std::string::npos);
    r = run("--config " + (dir / "missing.json").string());
    CHECK(r.code == 2);
    CHECK(r.out.find("missing.json") != std::string::npos);
    // A good config: the flags on the command line override its values.
    const auto good = write("good.json", R"({"board": "emu-ring8", "frames": 0, "ae": "fixed:-1", "stats-json": ")" +
                                             (dir / "from-config.json").string() + R"("})");
    r = run("--config " + good);
    CHECK(r.code == 2); // fixed:-1 is named
    CHECK(r.out.find("key 'ae'") != std::string::npos);
    const auto good2 = write("good2.json", R"({"board": "nonexistent-board", "frames": 0, "stats-json": ")" +
                                              (dir / "from-config.json").string() + R"("})");
    r = run("--config " + good2 + " --board emu-ring8");
    CHECK(r.code == 0);
    CHECK(fs::exists(dir / "from-config.json"));
    // A stats file whose directory cannot exist is refused before streaming; a missing
    // directory is made.
    r = run("--board emu-ring8 --frames 0 --stats-json " + (fs::path(good) / "stats.json").string());
    CHECK(r.code == 2);
    CHECK(r.out.find("good.json/stats.json: cannot create") != std::string::npos);
    CHECK(r.out.find("bring-up") == std::string::npos);
    r = run("--board emu-ring8 --frames 0 --stats-json " + (dir / "made" / "stats.json").string());
    CHECK(r.code == 0);
    CHECK(fs::exists(dir / "made" / "stats.json"));
}

TEST_CASE("camheadd: bad board files are refused naming the file")
{
    const auto dir = scratch("board");
    auto r = run("--board " + (dir / "none.json").string());
    CHECK(r.code == 2); // no such board: a usage error
    CHECK(r.out.find("none.json") != std::string::npos);
    std::ofstream(dir / "broken.json") << "{\"schema\": \"camhead-board/1\", \"name\": 5}";
    r = run("--board " + (dir / "broken.json").string());
    CHECK(r.code == 2); // a board file that cannot be used: a config error, before bring-up
    CHECK(r.out.find("broken.json") != std::string::npos);
    CHECK(r.out.find("bring-up done") == std::string::npos);
    r = run("--board /dev/zero"); // refused at the size cap, not read forever
    CHECK(r.code == 2);
    CHECK(r.out.find("/dev/zero") != std::string::npos);
}

TEST_CASE("camheadd: a mode the board's DDR cannot carry is named once at start, and still streams")
{
    // emu-ring8 as if its PL used the ZedBoard's DDR3: eight full-size RGB48 rings at 30 fps
    // are more than it moves (camhead_budget), whatever the panorama size.
    const auto dir = scratch("budget");
    nlohmann::json board = readJson(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/emu-ring8/board.json");
    const std::filesystem::path bsp = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/emu-ring8";
    board["rig"] = (bsp / board["rig"].get<std::string>()).lexically_normal().string();
    board["hdmi"]["emu_monitor_edid"] =
        (bsp / board["hdmi"]["emu_monitor_edid"].get<std::string>()).lexically_normal().string();
    board["memory"]["ddr"] = "ddr3-1066-x32";
    std::ofstream(dir / "zed-ddr.json") << board.dump(2);
    auto r = run("--board " + (dir / "zed-ddr.json").string() + " --frames 1 --size 256x128");
    CHECK(r.code == 0);
    INFO(r.out);
    const auto at = r.out.find("warning: budget: emu-ring8 at 256x128 K=2, 30.0 fps moves 7.29 GB/s of "
                               "ddr3-1066-x32's usable 2.99 GB/s (244 %, does not fit; up to 12.3 fps fit)");
    CHECK(at != std::string::npos);
    CHECK(r.out.find("warning: budget", at + 1) == std::string::npos);
    // The shipped emulated board names no DDR: nothing is said.
    r = run("--board emu-ring8 --frames 1 --size 64x32");
    CHECK(r.code == 0);
    CHECK(r.out.find("budget") == std::string::npos);
}

TEST_CASE("camheadd: a rig whose cameras do not match the board's slots is refused before bring-up")
{
    const auto dir = scratch("rig-slots");
    nlohmann::json board = readJson(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/emu-ring8/board.json");
    const std::filesystem::path bsp = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp";
    board["hdmi"]["emu_monitor_edid"] =
        (bsp / "emu-ring8" / board["hdmi"]["emu_monitor_edid"].get<std::string>()).lexically_normal().string();
    board["rig"] = (bsp / "rigs/hemisphere49-vga.json").string(); // 49 cameras on 8 slots
    std::ofstream(dir / "more.json") << board.dump(2);
    auto r = run("--board " + (dir / "more.json").string() + " --frames 1 --size 64x32");
    CHECK(r.code == 2);
    CHECK(r.out.find("has 49 cameras but board emu-ring8 has no camera slot for cameras 8..48: they have no "
                     "receiver") != std::string::npos);
    CHECK(r.out.find("bring-up") == std::string::npos);
    board["rig"] = (bsp / "rigs/ring4-mixed-320.json").string(); // 4 cameras on 8 slots
    std::ofstream(dir / "fewer.json") << board.dump(2);
    r = run("--board " + (dir / "fewer.json").string() + " --frames 1 --size 64x32");
    CHECK(r.code == 2);
    INFO(r.out);
    CHECK(r.out.find("has 4 cameras: camera slot 4 of board emu-ring8 has none") != std::string::npos);
    CHECK(r.out.find("bring-up") == std::string::npos);
    // A slot missing in the middle leaves its rig camera without a receiver just the same.
    board["rig"] = (bsp / "rigs/ring8-imx219.json").string();
    auto& sensors = board["sensors"];
    sensors.erase(sensors.begin() + 3);
    std::ofstream(dir / "gap.json") << board.dump(2);
    r = run("--board " + (dir / "gap.json").string() + " --frames 1 --size 64x32");
    CHECK(r.code == 2);
    CHECK(r.out.find("has 8 cameras but board emu-ring8 has no camera slot for cameras 3: they have no receiver") !=
          std::string::npos);
}

TEST_CASE("camheadd: design-mismatch is refused with both ids, exit 5")
{
    // The stats file is written also when bring-up refuses: exit_code and error, no frames.
    const auto dir = scratch("mismatch");
    auto r = run("--board emu-ring8 --inject design-mismatch --stats-json " + (dir / "s.json").string());
    CHECK(r.code == 5);
    CHECK(r.out.find("0x50414e01") != std::string::npos);
    CHECK(r.out.find("0x50414efe") != std::string::npos);
    const auto stats = readJson(dir / "s.json");
    CHECK(stats["exit_code"] == 5);
    CHECK(stats["frames"] == 0);
    CHECK(stats["board"] == "emu-ring8");
    CHECK(stats["error"].get<std::string>().find("bringup: bring-up refused") == 0);
    // A board that does not load is a configuration error: no output directory is left behind.
    const auto unmade = dir / "never";
    r = run("--board emu-nope --output png:" + unmade.string());
    CHECK(r.code == 2);
    CHECK_FALSE(std::filesystem::exists(unmade));
    r = run("--board emu-ring8 --inject sensor-explode:1");
    CHECK(r.code == 2);
    CHECK(r.out.find("sensor-explode:1") != std::string::npos);
    r = run("--board emu-ring8 --inject sensor-die:9@2");
    CHECK(r.code == 2); // checked against the board before bring-up
    CHECK(r.out.find("no camera slot 9") != std::string::npos);
    CHECK(r.out.find("bring-up") == std::string::npos);
}

TEST_CASE("camheadd: sensor-nack comes up degraded, exit 3, stats name the camera")
{
    const auto dir = scratch("nack");
    auto r = run("--board emu-ring8 --inject sensor-nack:5 --stats-json " + (dir / "s.json").string());
    CHECK(r.code == 3);
    CHECK(r.out.find("7 of 8 sensors up") != std::string::npos);
    const auto stats = readJson(dir / "s.json");
    CHECK(stats["cameras"][5]["state"] == "absent");
    CHECK(stats["cameras"][4]["state"] == "up");
    CHECK(stats["failed_cameras"] == Json::array({5}));
    CHECK(stats["bringup"]["ms"].get<double>() > 6.7);
}

TEST_CASE("camheadd: the faults camhead-diag knows play in the daemon too; old names warn once")
{
    // sensor-corrupt: the chip id reads back inverted, so the sensor does not come up.
    auto corrupt = run("--board emu-ring8 --inject sensor-corrupt:5");
    CHECK(corrupt.code == 3);
    CHECK(corrupt.out.find("7 of 8 sensors up") != std::string::npos);
    // hw-set and design-mismatch reach the same register of the same model.
    auto other = run("--board emu-ring8 --inject hw-set:sysid.DESIGN_ID=0x50414efe");
    CHECK(other.code == 5);
    CHECK(other.out.find("0x50414efe") != std::string::npos);
    // A bad register is refused before bring-up, by the registry's check.
    auto bad = run("--board emu-ring8 --inject stuck-low:sysid.NOPE:0x1");
    CHECK(bad.code == 2);
    CHECK(bad.out.find("--inject stuck-low:sysid.NOPE:0x1: sysid has no register NOPE") != std::string::npos);
    // bus-stuck was camhead-diag's name for mux-stuck: accepted, with one warning.
    auto old = run("--board emu-ring8 --inject bus-stuck:cam-mux");
    CHECK(old.code == 3);
    const std::string warning = "camheadd: warning: --inject bus-stuck is deprecated; use mux-stuck\n";
    CHECK(old.out.find(warning) != std::string::npos);
    CHECK(old.out.find(warning) == old.out.rfind(warning));
    CHECK(old.out.find("0 of 8 sensors up") != std::string::npos);
}

TEST_CASE("camheadd: a LUT CRC error with views streaming reloads every LUT and goes on")
{
    const auto dir = scratch("crc-views");
    const auto stats = (dir / "s.json").string();
    auto r = run(quick + " --frames 3 --view v:10,0,60,32x16 --inject lut-crc --stats-json " + stats + " --output png:" +
                 (dir / "png").string());
    INFO(r.out);
    CHECK(r.code == 0);
    const auto s = readJson(stats);
    CHECK(s["frames"] == 3);
    CHECK(s["health"]["lut_crc_errors"] == 1);
    CHECK(s["health"]["lut_reloads"] == 1);
    CHECK(fs::exists(dir / "png" / "view-v-0003.png"));
}

TEST_CASE("camheadd: mid-stream faults are handled, counted and logged once")
{
    const auto dir = scratch("faults");
    const auto stats = (dir / "s.json").string();
    auto r = run(quick + " --frames 4 --log-json --stats-json " + stats +
                 " --inject sensor-die:3@2 --inject frame-timeout:2@3 --inject lut-crc --inject i2c-stuck:cam-i2c@3");
    INFO(r.out);
    CHECK(r.code == 3); // a sensor is down
    const auto s = readJson(stats);
    CHECK(s["exit_code"] == 3);
    CHECK(s["error"].is_null()); // degraded, not failed
    CHECK(s["frames"] == 4);
    CHECK(s["cameras"][3]["state"] == "failed");
    CHECK(s["cameras"][2]["state"] == "up");
    CHECK(s["failed_cameras"] == Json::array({3}));
    const auto& h = s["health"];
    CHECK(h["sensor_failures"] == 1);
    CHECK(h["lut_rebuilds"] == 1);
    CHECK(h["frame_timeouts"] == 1);
    CHECK(h["receiver_restarts"] == 1);
    CHECK(h["lut_crc_errors"] == 1);
    CHECK(h["lut_reloads"] == 1);
    CHECK(h["i2c_stuck"] == 1);
    CHECK(h["i2c_recoveries"] >= 1);
    CHECK(s["coverage"].get<double>() > 0.3);
    CHECK(s["coverage"].get<double>() < 0.6);
    CHECK(s["fps"]["virtual"].get<double>() > 10);
    // The per-frame series and its chart: one value per frame and camera, the failed camera too.
    REQUIRE(s["series"]["frames"] == Json::array({1, 2, 3, 4}));
    REQUIRE(s["series"]["cameras"].size() == 8);
    for (const auto& cam : s["series"]["cameras"]) {
        CHECK(cam["exposure_us"].size() == 4);
        CHECK(cam["gain"].size() == 4);
    }
    CHECK(s["series"]["cameras"][0]["exposure_us"][3] == s["cameras"][0]["exposure_us"]);
    const auto chart = camhead::image::readPng8(dir / "s-exposure.png");
    REQUIRE(chart);
    CHECK(chart->width >= 600);
    CHECK(chart->height >= 400);
    // JSON-lines logs: every event once.
    std::istringstream lines(r.out);
    std::string line;
    std::map<std::string, int> events;
    while (std::getline(lines, line))
        if (!line.empty() && line[0] == '{')
            events[Json::parse(line)["event"].get<std::string>()]++;
    CHECK(events["sensor_failures"] == 1);
    CHECK(events["frame_timeouts"] == 1);
    CHECK(events["lut_crc_errors"] == 1);
    CHECK(events["i2c_stuck"] == 1);
    CHECK(events["stop"] == 1);
}

TEST_CASE("camheadd: a camera whose first frame is lost is waited for; one that never sends is dropped")
{
    const auto dir = scratch("first-frame");
    const auto stats = (dir / "s.json").string();
    // The receive path restarts and the first panorama waits one frame period for camera 0.
    auto r = run(quick + " --frames 3 --stats-json " + stats + " --inject frame-timeout:0@1");
    INFO(r.out);
    CHECK(r.code == 0);
    auto s = readJson(stats);
    CHECK(s["frames"] == 3);
    CHECK(s["cameras"][0]["state"] == "up");
    CHECK(s["health"]["frame_timeouts"] == 1);
    CHECK(s["health"]["receiver_restarts"] == 1);
    CHECK(r.out.find("receiver camrx0 got no frame at frame 1; restarting its receive path") != std::string::npos);
    // A receiver that cannot be enabled never has a frame: dropped after its restarts, the run goes on.
    r = run(quick + " --frames 3 --stats-json " + stats + " --inject stuck-low:camrx1.CTRL:0x1");
    INFO(r.out);
    CHECK(r.code == 3); // a camera is down
    s = readJson(stats);
    CHECK(s["frames"] == 3);
    CHECK(s["cameras"][1]["state"] == "failed");
    CHECK(s["failed_cameras"] == Json::array({1}));
    CHECK(r.out.find("camera 1 failed after frame 0: no frames after 2 receive-path restarts") != std::string::npos);
    // A stitcher that never starts ends the run; its stats say with which exit code and why.
    r = run(quick + " --frames 3 --stats-json " + stats + " --inject ignore-writes:stitcher.CTRL");
    INFO(r.out);
    CHECK(r.code == 1);
    s = readJson(stats);
    CHECK(s["exit_code"] == 1);
    CHECK(s["frames"] == 0);
    REQUIRE(s["error"].is_string());
    CHECK(s["error"].get<std::string>().rfind("frame: frame 1: timeout: stitcher: frame did not complete", 0) == 0);
}

TEST_CASE("camheadd: y4m on stdout reads back in ffprobe, text goes to stderr")
{
    const auto dir = scratch("y4m");
    const auto probe = dir / "probe.txt";
    const std::string cmd = camheadd + quick + " --frames 2 --output y4m:- 2>" + (dir / "log.txt").string() +
                            " | ffprobe -v error -count_frames -show_entries stream=width,height,pix_fmt,nb_read_frames"
                            " -of default=noprint_wrappers=1 - > " +
                            probe.string() + " 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::ifstream in(probe);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    INFO(text);
    CHECK(text.find("width=64") != std::string::npos);
    CHECK(text.find("height=32") != std::string::npos);
    CHECK(text.find("pix_fmt=yuv420p") != std::string::npos);
    CHECK(text.find("nb_read_frames=2") != std::string::npos);
    std::ifstream log(dir / "log.txt");
    const std::string logText((std::istreambuf_iterator<char>(log)), {});
    CHECK(logText.find("bring-up done") != std::string::npos);
    // The summary's virtual rate is the sensors' (about 30 fps), measured between the
    // first and the last panorama, not overstated by the frame already under way at start.
    const auto at = logText.find(" s virtual (");
    REQUIRE(at != std::string::npos);
    CHECK(std::stod(logText.substr(at + 12)) == Approx(30.0).margin(0.1));
}

TEST_CASE("camheadd: control socket while streaming, then SIGTERM stops cleanly with exit 4")
{
    const auto dir = scratch("control");
    const std::string sock = (fs::temp_directory_path() / ("camheadd-test-" + std::to_string(getpid()))).string();
    const std::string stats = (dir / "s.json").string();
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const std::string log = (dir / "log.txt").string();
        std::freopen(log.c_str(), "w", stdout);
        std::freopen(log.c_str(), "a", stderr);
        const std::string command = "exec " + camheadd + " --board emu-ring8 --size 64x32 --no-noise --frames inf" +
                                    " --control '" + sock + "' --stats-json '" + stats + "'" +
                                    " --control-allow-write --snapshot-dir '" + (dir / "snaps").string() + "'";
        execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    int fd = -1;
    for (int i = 0; i < 600 && fd < 0; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::strncpy(a.sun_path, sock.c_str(), sizeof a.sun_path - 1);
        if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0)
            fd = s;
        else
            ::close(s);
    }
    REQUIRE(fd >= 0);
    std::string pending;
    auto ask = [&](const std::string& request) {
        const std::string line = request + "\n";
        REQUIRE(::send(fd, line.data(), line.size(), MSG_NOSIGNAL) == ssize_t(line.size()));
        for (;;) {
            if (auto nl = pending.find('\n'); nl != std::string::npos) {
                auto reply = Json::parse(pending.substr(0, nl));
                pending.erase(0, nl + 1);
                return reply;
            }
            char buf[4096];
            const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
            REQUIRE(n > 0);
            pending.append(buf, std::size_t(n));
        }
    };
    Json status;
    for (int i = 0; i < 600; ++i) {
        status = ask(R"({"id": 1, "cmd": "status"})");
        if (status["frame"].get<int>() >= 1)
            break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    CHECK(status["id"] == 1);
    CHECK(status["ok"] == true);
    CHECK(status["state"] == "streaming");
    CHECK(status["board"] == "emu-ring8");
    REQUIRE(status["cameras"].size() == 8);
    CHECK(status["cameras"][0]["state"] == "up");
    CHECK(status["cameras"][0]["exposure_us"].get<double>() > 9000);

    auto id = ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 4})");
    CHECK(id["ok"] == true);
    CHECK(id["value"] == 0x50414e01);
    CHECK(ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 6})")["ok"] == false);
    CHECK(ask(R"({"cmd": "reg.read", "instance": "nosuch", "offset": 0})")["error"].get<std::string>().find("nosuch") !=
          std::string::npos);
    CHECK(ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 1048576})")["ok"] == false);
    auto ro = ask(R"({"cmd": "reg.write", "instance": "sysid", "offset": 4, "value": 1})");
    CHECK(ro["ok"] == false);
    CHECK(ro["error"].get<std::string>().find("read-only") != std::string::npos);
    auto regs = ask(R"({"cmd": "regs"})");
    REQUIRE(regs["instances"].size() >= 13);
    CHECK(regs["instances"][0]["instance"] == "sysid");
    CHECK(regs["instances"][0]["base"] == 0x43c00000);
    CHECK(regs["instances"][0]["size"] == 65536);
    CHECK(ask(R"({"cmd": "set", "blend": "nearest"})")["blend"] == "nearest");
    CHECK(ask(R"({"cmd": "set", "ae": "fixed:5000"})")["ae"] == "fixed:5000");
    CHECK(ask(R"({"cmd": "set", "ae": "sideways"})")["ok"] == false);
    CHECK(ask(R"({"cmd": "set", "blend": 3})")["ok"] == false);
    auto snap = ask(R"({"cmd": "snapshot", "path": "snap.png"})");
    CHECK(snap["path"] == (dir / "snaps" / "snap.png").string());
    CHECK(fs::exists(dir / "snaps" / "snap.png"));
    auto st = ask(R"({"cmd": "stats"})");
    CHECK(st["stats"]["board"] == "emu-ring8");
    CHECK(st["stats"]["frames"].get<int>() >= 1);
    CHECK(ask("garbage")["ok"] == false);
    CHECK(ask(R"({"cmd": "launch"})")["error"] == "unknown cmd 'launch'");
    ::close(fd);

    REQUIRE(::kill(pid, SIGTERM) == 0);
    int wstatus = 0;
    REQUIRE(::waitpid(pid, &wstatus, 0) == pid);
    REQUIRE(WIFEXITED(wstatus));
    CHECK(WEXITSTATUS(wstatus) == 4);
    CHECK(!fs::exists(sock));
    std::ifstream log(dir / "log.txt");
    const std::string text((std::istreambuf_iterator<char>(log)), {});
    CHECK(text.find("stopping on SIGTERM") != std::string::npos);
    CHECK(text.find("sensors in standby") != std::string::npos);
    CHECK(occurrences(text, "control: wrote") == 0); // the refused write was not performed
    const auto s = readJson(stats);
    CHECK(s["cameras"][0]["exposure_us"].get<double>() < 5100);
}

TEST_CASE("camheadd: SIGHUP (the terminal gone) stops cleanly like SIGTERM: exit 4, standby, stats")
{
    const auto dir = scratch("sighup");
    const std::string sock = (fs::temp_directory_path() / ("camheadd-hup-" + std::to_string(getpid()))).string();
    const std::string stats = (dir / "s.json").string();
    Background daemon("--board emu-ring8 --size 64x32 --no-noise --frames inf --control '" + sock + "' --stats-json '" +
                          stats + "'",
                      dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    CHECK(daemon.stop(SIGHUP) == 4);
    const std::string log = daemon.log();
    CHECK(log.find("stopping on SIGHUP") != std::string::npos);
    CHECK(log.find("sensors in standby") != std::string::npos);
    CHECK(readJson(stats)["exit_code"] == 4);
}

TEST_CASE("camheadd: LUT cache keyed by calibration and grid; a corrupt file is rebuilt with a warning")
{
    const auto dir = scratch("lutcache");
    const std::string cache = (dir / "cache").string();
    const std::string args = quick + " --frames 1 --lut-cache " + cache;
    auto first = run(args);
    REQUIRE(first.code == 0);
    CHECK(first.out.find("LUT built, cached in") != std::string::npos);
    // A hit makes the file the newest (the cache is pruned by modification time).
    const auto aged = fs::file_time_type::clock::now() - std::chrono::hours(24);
    for (const auto& e : fs::directory_iterator(cache))
        fs::last_write_time(e.path(), aged);
    auto second = run(args);
    REQUIRE(second.code == 0);
    CHECK(second.out.find("LUT cache " + cache) != std::string::npos);
    for (const auto& e : fs::directory_iterator(cache))
        CHECK(fs::last_write_time(e.path()) > aged + std::chrono::hours(1));
    // Another grid is another key.
    auto other = run(quick + " --frames 1 --blend nearest --lut-cache " + cache);
    CHECK(other.out.find("LUT built, cached in") != std::string::npos);
    fs::path lutFile;
    for (const auto& e : fs::directory_iterator(cache))
        if (e.path().extension() == ".lut" && e.path().string().find("feather") != std::string::npos)
            lutFile = e.path();
    REQUIRE(!lutFile.empty());
    {
        std::fstream f(lutFile, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(-1, std::ios::end);
        f.put('\x5a'); // an entry byte: the CRC no longer matches
    }
    auto corrupt = run(args + " --stats-json " + (dir / "s.json").string());
    CHECK(corrupt.code == 0);
    CHECK(occurrences(corrupt.out, "rebuilding it") == 1);
    { // the warning names the file once, not "LUT cache X: X: entries CRC32..."
        const auto end = corrupt.out.find("rebuilding it");
        const auto start = corrupt.out.rfind('\n', end) + 1;
        CHECK(occurrences(corrupt.out.substr(start, end - start), lutFile.filename().string()) == 1);
    }
    CHECK(readJson(dir / "s.json")["health"]["lut_cache_corrupt"] == 1);
    auto again = run(args);
    CHECK(again.out.find("LUT cache " + cache) != std::string::npos);
}

TEST_CASE("camheadd --blend multiband[:L]: the stitcher blends through pyramids; refused with HDR, bad levels")
{
    const auto dir = scratch("multiband");
    auto run3 = run(quick + " --frames 2 --blend multiband:3 --no-lut-cache --stats-json " + (dir / "s.json").string());
    REQUIRE(run3.code == 0);
    CHECK(run3.out.find("blend multiband:3, K=2") != std::string::npos);
    CHECK(readJson(dir / "s.json")["blend"] == "multiband:3");
    auto bad = run(quick + " --frames 1 --blend multiband:7");
    CHECK(bad.code == 2);
    CHECK(bad.out.find("multiband[:1..6]") != std::string::npos);
    auto hdr = run(quick + " --frames 1 --blend multiband --hdr pairs");
    CHECK(hdr.code == 2);
    CHECK(hdr.out.find("does not combine with --hdr pairs") != std::string::npos);
}
