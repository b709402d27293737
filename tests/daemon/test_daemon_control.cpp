// camheadd's control socket hardening end to end: bytes that are not UTF-8, write commands
// behind --control-allow-write, snapshot confined to --snapshot-dir, reg.write guards, a
// second daemon on a live socket, idle clients; and the checks made before bring-up.
#include "camheadd_run.hpp"
#include "small_ring.hpp"

#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <vector>

using Json = nlohmann::json;
namespace fs = std::filesystem;
using namespace camhead::test;

namespace {

const std::string quick = " --board emu-ring8 --size 64x32 --no-noise --no-lut-cache";

std::string socketPath(const std::string& name)
{
    return (fs::temp_directory_path() / ("camheadd-ctl-" + std::to_string(::getpid()) + "-" + name)).string();
}

std::string errorOf(const Json& reply)
{
    return reply.value("error", std::string());
}

// Waits (asking status) until the daemon has streamed a frame.
void waitForFrame(Background& daemon)
{
    for (int i = 0; i < 2400; ++i) {
        if (daemon.ask(R"({"cmd": "status"})")["frame"].get<int>() >= 1)
            return;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    FAIL("no frame streamed");
}

} // namespace

TEST_CASE("camheadd --control: bad bytes are answered, writes are guarded, the run ends cleanly")
{
    const auto dir = scratch("control-hardening");
    const auto sock = socketPath("rw");
    const auto snaps = dir / "snaps";
    Background daemon(quick + " --frames inf --control '" + sock + "' --stats-json '" + (dir / "s.json").string() +
                          "' --control-allow-write --control-write-uid " + std::to_string(::getuid()) +
                          " --snapshot-dir '" + snaps.string() + "'",
                      dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    // Each of these aborted camheadd (type_error.316, out_of_range.406).
    for (const std::string& line : {std::string("\xff"), std::string("{\"cmd\":\"nope\xff\"}"),
                                   std::string("{\"cmd\":\"status\",\"x\":1e999}")}) {
        const auto r = daemon.ask(line);
        CHECK(r["ok"] == false);
        CHECK(errorOf(r).find("not valid JSON") != std::string::npos);
    }
    waitForFrame(daemon);

    // set is atomic: a bad blend leaves the good ae unapplied.
    auto set = daemon.ask(R"({"cmd": "set", "ae": "fixed:7000", "blend": "bogus"})");
    CHECK(set["ok"] == false);
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "fixed:10000");
    CHECK(daemon.ask(R"({"cmd": "set", "ae": "fixed:7000", "colour": "red"})")["ok"] == false);
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "fixed:10000");
    CHECK(daemon.ask(R"({"cmd": "set", "ae": "fixed:7000"})")["ae"] == "fixed:7000");

    // reg.read: an offset that wraps is refused before the HAL.
    auto wrap = daemon.ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 18446744073709551612})");
    CHECK(wrap["ok"] == false);
    CHECK(errorOf(wrap).find("18446744073709551612 of sysid is outside its 65536-byte window") != std::string::npos);
    auto unaligned = daemon.ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 6})");
    CHECK(errorOf(unaligned).find("offset 6 of sysid is not 4-aligned") != std::string::npos);
    // reg.write: a DMA address of a running core only with "force".
    auto ring = daemon.ask(R"({"cmd": "reg.write", "instance": "camrx0", "offset": 16, "value": 0})");
    CHECK(ring["ok"] == false);
    CHECK(errorOf(ring).find("camrx0.RING_ADDR0") != std::string::npos);
    CHECK(errorOf(ring).find("\"force\": true") != std::string::npos);
    auto size = daemon.ask(R"({"cmd": "reg.write", "instance": "stitcher", "offset": 40, "value": 1, "force": 1})");
    CHECK(size["ok"] == false); // force must be a boolean
    auto scratchReg = daemon.ask(R"({"cmd": "reg.write", "instance": "sysid", "offset": 20, "value": 4660})");
    CHECK(scratchReg["value"] == 4660);
    // Registers the stream owns, from the map's "guarded" key: each of these stopped the head.
    for (const auto& [request, name] : std::vector<std::pair<std::string, std::string>>{
             {R"({"cmd": "reg.write", "instance": "stitcher", "offset": 52, "value": 4096})", "stitcher.LUT_K"},
             {R"({"cmd": "reg.write", "instance": "sysid", "offset": 52, "value": 0})", "sysid.FSYNC_PERIOD"},
             {R"({"cmd": "reg.write", "instance": "sysid", "offset": 52, "value": 100})", "sysid.FSYNC_PERIOD"},
             {R"({"cmd": "reg.write", "instance": "sysid", "offset": 24, "value": 1})", "sysid.CTRL"}}) {
        INFO(request);
        auto r = daemon.ask(request);
        CHECK(r["ok"] == false);
        CHECK(errorOf(r).find(name + " may not be written while streaming: ") != std::string::npos);
        CHECK(errorOf(r).find("\"force\": true") != std::string::npos);
    }
    CHECK(daemon.ask(R"({"cmd": "status"})")["frame"].get<int>() >= 1);

    // snapshot: names inside --snapshot-dir only, never over a file.
    auto snap = daemon.ask(R"({"cmd": "snapshot", "path": "a.png"})");
    CHECK(snap["path"] == (snaps / "a.png").string());
    CHECK(fs::is_regular_file(snaps / "a.png"));
    const auto size1 = fs::file_size(snaps / "a.png");
    CHECK(daemon.ask(R"({"cmd": "snapshot", "path": "a.png"})")["ok"] == false);
    CHECK(fs::file_size(snaps / "a.png") == size1);
    fs::create_symlink(dir / "elsewhere.png", snaps / "link.png");
    CHECK(daemon.ask(R"({"cmd": "snapshot", "path": "link.png"})")["ok"] == false);
    CHECK(!fs::exists(dir / "elsewhere.png"));
    for (const char* bad : {"../escape.png", "/tmp/abs.png", "sub/x.png", ".hidden.png"}) {
        INFO(bad);
        auto r = daemon.ask(R"({"cmd": "snapshot", "path": ")" + std::string(bad) + "\"}");
        CHECK(r["ok"] == false);
        CHECK(errorOf(r).find("--snapshot-dir") != std::string::npos);
    }
    CHECK(!fs::exists(dir / "escape.png"));
    auto generated = daemon.ask(R"({"cmd": "snapshot"})");
    auto generated2 = daemon.ask(R"({"cmd": "snapshot"})");
    REQUIRE(generated["ok"] == true);
    REQUIRE(generated2["ok"] == true);
    CHECK(fs::path(generated["path"].get<std::string>()).parent_path() == snaps);
    CHECK(generated["path"] != generated2["path"]);
    CHECK(fs::is_regular_file(generated2["path"].get<std::string>()));

    // A second daemon on the same socket is refused before bring-up; the socket stays live.
    auto second = run(quick + " --frames 1 --control '" + sock + "'");
    CHECK(second.code == 1);
    CHECK(second.out.find("another process is listening") != std::string::npos);
    CHECK(second.out.find("bring-up") == std::string::npos);
    CHECK(daemon.ask(R"({"id": 2, "cmd": "status"})")["ok"] == true);

    CHECK(daemon.stop() == 4);
    CHECK(!fs::exists(sock));
    const auto log = daemon.log();
    INFO(log);
    CHECK(log.find("uid " + std::to_string(::getuid())) != std::string::npos); // SO_PEERCRED logged
    CHECK(log.find("sensors in standby") != std::string::npos);
    CHECK(log.find("control: wrote 0x00001234 to sysid.SCRATCH") != std::string::npos);
    CHECK(log.find("to camrx0.RING_ADDR0") == std::string::npos);
    const auto stats = readJson(dir / "s.json");
    CHECK(stats["ae"] == "fixed:7000");
}

TEST_CASE("camheadd --control: a forced FSYNC_PERIOD of 1 tick misses triggers but never freezes the daemon")
{
    // The emulated head scheduled a frame event every 10 ns: 100% CPU, SIGTERM ignored.
    const auto dir = scratch("control-fsync-tick");
    const auto sock = socketPath("tick");
    Background daemon(quick + " --frames inf --control '" + sock + "' --control-allow-write", dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    waitForFrame(daemon);
    auto tick = daemon.ask(R"({"cmd": "reg.write", "instance": "sysid", "offset": 52, "value": 1, "force": true})");
    CHECK(tick["ok"] == true);
    const int code = daemon.stop(); // ends by itself (no camera is up) or on SIGTERM
    CHECK((code == 1 || code == 4));
    CHECK(!fs::exists(sock));
    INFO(daemon.log());
    CHECK(daemon.log().find("sensors in standby") != std::string::npos);
}

TEST_CASE("camheadd --control without --control-allow-write: read-only; idle clients are closed; sd_notify")
{
    const auto dir = scratch("control-readonly");
    const auto sock = socketPath("ro");
    // systemd's side of the notify protocol: a datagram socket named by NOTIFY_SOCKET, drained
    // while the daemon runs (it sends WATCHDOG=1 every frame).
    const auto notifyPath = socketPath("notify");
    fs::remove(notifyPath);
    const int notifyFd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(notifyFd >= 0);
    sockaddr_un na{};
    na.sun_family = AF_UNIX;
    std::strncpy(na.sun_path, notifyPath.c_str(), sizeof na.sun_path - 1);
    REQUIRE(::bind(notifyFd, reinterpret_cast<sockaddr*>(&na), sizeof na) == 0);
    std::vector<std::string> notes;
    std::atomic<bool> draining{true};
    std::thread drain([&] {
        char buf[1024];
        while (draining) {
            pollfd p{notifyFd, POLLIN, 0};
            if (::poll(&p, 1, 50) == 1) {
                const ssize_t n = ::recv(notifyFd, buf, sizeof buf, 0);
                if (n > 0)
                    notes.emplace_back(buf, std::size_t(n));
            }
        }
    });
    ::setenv("NOTIFY_SOCKET", notifyPath.c_str(), 1);
    Background daemon(quick + " --frames inf --control '" + sock + "' --control-idle-timeout 0.5 --snapshot-dir '" +
                          (dir / "snaps").string() + "'",
                      dir / "log.txt", sock);
    ::unsetenv("NOTIFY_SOCKET");
    REQUIRE(daemon.connect());
    waitForFrame(daemon);
    CHECK(daemon.ask(R"({"cmd": "reg.read", "instance": "sysid", "offset": 0})")["value"] == 0x43414d48);
    CHECK(daemon.ask(R"({"cmd": "regs"})")["ok"] == true);
    CHECK(daemon.ask(R"({"cmd": "stats"})")["ok"] == true);
    for (const char* request : {R"({"cmd": "set", "ae": "fixed:5000"})",
                                      R"({"cmd": "reg.write", "instance": "sysid", "offset": 20, "value": 1})",
                                      R"({"cmd": "snapshot", "path": "x.png"})"}) {
        INFO(request);
        auto r = daemon.ask(request);
        CHECK(r["ok"] == false);
        CHECK(errorOf(r).find("--control-allow-write") != std::string::npos);
    }
    CHECK(!fs::exists(dir / "snaps" / "x.png"));
    // A client that sends nothing is told and closed (the daemon polls between frames).
    const int idle = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, sock.c_str(), sizeof a.sun_path - 1);
    REQUIRE(::connect(idle, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    std::string received;
    char buf[512];
    for (ssize_t n; (n = ::recv(idle, buf, sizeof buf, 0)) > 0;)
        received.append(buf, std::size_t(n));
    ::close(idle);
    CHECK(received.find("idle for more than 0.5 s") != std::string::npos);
    CHECK(daemon.stop() == 4);
    CHECK(daemon.log().find("closed idle client") != std::string::npos);
    CHECK(daemon.log().find("control: wrote") == std::string::npos);
    std::this_thread::sleep_for(std::chrono::milliseconds(200)); // datagrams already queued are read
    draining = false;
    drain.join();
    ::close(notifyFd);
    fs::remove(notifyPath);
    auto first = [&](const std::string& prefix) {
        for (std::size_t i = 0; i < notes.size(); ++i)
            if (notes[i].rfind(prefix, 0) == 0)
                return std::ptrdiff_t(i);
        return std::ptrdiff_t(-1);
    };
    INFO(notes.size() << " notifications");
    REQUIRE(first("READY=1") >= 0);
    CHECK(std::count(notes.begin(), notes.end(), "READY=1") == 1);
    CHECK(first("WATCHDOG=1") >= 0);
    CHECK(first("STATUS=streaming: ") >= 0);
    REQUIRE(first("STOPPING=1") >= 0);
    CHECK(first("READY=1") < first("STOPPING=1"));
}

TEST_CASE("camheadd: paths and names are checked before bring-up (exit 2); --version")
{
    const auto dir = scratch("prebringup");
    auto refusedEarly = [](const Run& r, const std::string& named) {
        INFO(r.out);
        CHECK(r.code == 2);
        CHECK(r.out.find(named) != std::string::npos);
        CHECK(r.out.find("bring-up") == std::string::npos);
    };
    refusedEarly(run("--board emu-ring8 --frames 1 --scene /nonexistent.jpg"), "/nonexistent.jpg");
    refusedEarly(run("--board nosuch --frames 1"), "nosuch");
    refusedEarly(run("--board emu-ring8 --frames 1 --output png:/proc/x"), "/proc/x");
    refusedEarly(run("--board emu-ring8 --frames 1 --output y4m:" + (dir / "none" / "x.y4m").string()), "x.y4m");
    refusedEarly(run("--board emu-ring8 --frames 1 --inject frame-timeout:8@1"), "no camera slot 8");
    refusedEarly(
        run("--board emu-ring8 --frames 1 --control " + socketPath("g") + " --control-group camhead-no-such-group"),
        "camhead-no-such-group");
    refusedEarly(run("--board emu-ring8 --frames 1 --control " + socketPath("s") + " --snapshot-dir /proc/x"),
                 "--snapshot-dir");
    refusedEarly(run("--board emu-ring8 --frames 1 --control " + (dir / "none" / "c.sock").string()), "c.sock");
    refusedEarly(run("--board emu-ring8 --control-idle-timeout -1"), "--control-idle-timeout");
    std::ofstream(dir / "huge.json") << R"({"board": "emu-ring8", "scene-yaw-rate": 1e999})";
    refusedEarly(run("--config " + (dir / "huge.json").string()), "huge.json: not valid JSON");

    auto version = run("--version");
    CHECK(version.code == 0);
    CHECK(version.out.rfind("camheadd ", 0) == 0);
    CHECK(version.out.find("PL design panohead") != std::string::npos);
    auto help = run("--help");
    for (const char* flag : {"--version", "--control-allow-write", "--control-write-uid", "--control-group",
                             "--control-idle-timeout", "--snapshot-dir"})
        CHECK(help.out.find(flag) != std::string::npos);
}

TEST_CASE("camheadd: no --scene on an emulated board warns; the stats file is written through a "
          "unique temporary")
{
    const auto dir = scratch("noscene");
    // The old fixed "<file>.tmp" name: a directory there made the stats write fail.
    fs::create_directories(dir / "s.json.tmp");
    auto r = run(quick + " --frames 1 --stats-json " + (dir / "s.json").string());
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(r.out.find("warning: no --scene") != std::string::npos);
    CHECK(readJson(dir / "s.json")["frames"] == 1);
    auto withScene = run(quick + " --frames 0");
    CHECK(withScene.out.find("no --scene") == std::string::npos); // nothing streamed, nothing to warn about
}

TEST_CASE("camheadd: a y4m path that is a directory, an unknown I2C bus and a refused rig exit 2 before bring-up")
{
    const auto dir = scratch("config-errors");
    auto y4m = run(quick + " --frames 1 --output y4m:" + dir.string());
    INFO(y4m.out);
    CHECK(y4m.code == 2);
    CHECK(y4m.out.find("--output y4m:" + dir.string() + ": is a directory") != std::string::npos);
    CHECK(y4m.out.find("bring-up") == std::string::npos);

    auto bus = run(quick + " --frames 1 --inject i2c-stuck:nosuch@2");
    INFO(bus.out);
    CHECK(bus.code == 2);
    CHECK(bus.out.find("--inject i2c-stuck:nosuch@2: no I2C bus nosuch on board emu-ring8") != std::string::npos);
    CHECK(bus.out.find("bring-up") == std::string::npos);

    const auto board = smallRing(dir);
    auto rig = readJson(dir / "rig.json");
    rig["cameras"][0]["fx"] = -1.0;
    std::ofstream(dir / "rig.json") << rig.dump(2);
    auto refused = run(" --board " + board.string() + " --size 64x32 --no-lut-cache --frames 1");
    INFO(refused.out);
    CHECK(refused.code == 2);
    CHECK(refused.out.find("rig: ") != std::string::npos);
    CHECK(refused.out.find("bring-up") == std::string::npos);
}

TEST_CASE("camheadd --control: set hdr_ratio and ae change the HDR pairs controller; refused without --hdr pairs")
{
    const auto dir = scratch("control-hdr");
    const auto sock = socketPath("hdr");
    Background daemon(quick + " --frames inf --ae on --hdr pairs --control '" + sock + "' --control-allow-write",
                      dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    waitForFrame(daemon);
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "on hdr pairs:coverage"); // the default placement
    auto set = daemon.ask(R"({"cmd": "set", "hdr_ratio": 8})");
    CHECK(set["ok"] == true);
    CHECK(set["hdr_ratio"] == 8.0);
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "on hdr pairs:8");
    set = daemon.ask(R"({"cmd": "set", "hdr_ratio": "adaptive", "ae": "global"})");
    CHECK(set["ok"] == true);
    CHECK(set["hdr_ratio"] == "adaptive");
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "global hdr pairs:adaptive");
    set = daemon.ask(R"({"cmd": "set", "hdr_ratio": "coverage"})");
    CHECK(set["hdr_ratio"] == "coverage");
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "global hdr pairs:coverage");
    set = daemon.ask(R"({"cmd": "set", "hdr_ratio": "adaptive"})");
    CHECK(set["hdr_ratio"] == "adaptive");
    // Refused values change nothing.
    for (const char* bad : {R"({"cmd": "set", "hdr_ratio": 0.5})", R"({"cmd": "set", "hdr_ratio": [4]})",
                            R"({"cmd": "set", "hdr_ratio": 8, "ae": "fixed:abc"})",
                            R"({"cmd": "set", "hdr_ratio": 8, "blend": "bogus"})"}) {
        INFO(bad);
        CHECK(daemon.ask(bad)["ok"] == false);
    }
    CHECK(daemon.ask(R"({"cmd": "stats"})")["stats"]["ae"] == "global hdr pairs:adaptive");
    // Every camera still has a class.
    const Json stats = daemon.ask(R"({"cmd": "stats"})"); // held: a range-for over a temporary's member dangles
    for (const auto& cam : stats["stats"]["cameras"])
        CHECK((cam["exposure_class"] == "long" || cam["exposure_class"] == "short"));
}

TEST_CASE("camheadd --control: set hdr_ratio without --hdr pairs is refused")
{
    const auto dir = scratch("control-nohdr");
    const auto sock = socketPath("nohdr");
    Background daemon(quick + " --frames inf --control '" + sock + "' --control-allow-write", dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    waitForFrame(daemon);
    const auto r = daemon.ask(R"({"cmd": "set", "hdr_ratio": 8})");
    CHECK(r["ok"] == false);
    CHECK(errorOf(r).find("--hdr pairs") != std::string::npos);
}

TEST_CASE("camheadd --view: refused before bring-up (exit 2) when malformed, out of range or a name twice")
{
    const std::vector<std::pair<std::string, std::string>> refused{
        {"--view front", "no NAME:"},
        {"--view front:0,0,60", "expected NAME:YAW,PITCH,HFOV,WxH"},
        {"--view front:181,0,60,64x36", "bad yaw"},
        {"--view front:0,-91,60,64x36", "bad pitch"},
        {"--view front:0,0,0,64x36", "bad hfov"},
        {"--view front:0,0,151,64x36", "bad hfov"},
        {"--view front:0,0,60,8x8", "16x8..4096x2048"},
        {"--view front:0,0,60,8192x36", "max_out_width"},
        {"--view 'fr ont:0,0,60,64x36'", "letters, digits"},
        {"--view front:0,0,60,64x36 --view front:10,0,60,64x36", "names are unique"},
        {"--view front:0,0,60,64x36 --output hdmi:views=front,back", "no --view named 'back'"},
        {"--view a:0,0,60,64x36 --view b:0,0,60,64x36 --view c:0,0,60,64x36 --view d:0,0,60,64x36 "
         "--view e:0,0,60,64x36", "at most 4 views"},
    };
    for (const auto& [args, message] : refused) {
        const auto r = run("--board emu-ring8 --frames 1 " + args);
        INFO(args << ": " << r.out);
        CHECK(r.code == 2);
        CHECK(r.out.find("--view") != std::string::npos);
        CHECK(r.out.find(message) != std::string::npos);
        CHECK(r.out.find("PL design id") == std::string::npos);
    }
}

TEST_CASE("camheadd --view: each view in its own PNG; set view moves one live, a bad one changes nothing", "[view]")
{
    const std::string scene = " --scene " + std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg";
    const std::string views = " --view front:0,0,60,64x36 --view side:-90,10,40,48x32";
    // The view moved to 30 degrees, streamed from the start: what a moved view must show.
    // The ring at a quarter of its sensor size (what each frame renders).
    const auto boards = scratch("views-board");
    const std::string small = " --board " + smallBoard(boards).string() + " --size 64x32 --no-noise --no-lut-cache";
    const auto still = scratch("views-still");
    // Two frames: with --frames 1 the HDMI capture (what the monitor last showed) had a black bottom half.
    auto r = run(small + scene + " --frames 2 --view front:30,0,60,64x36 --view side:-90,10,40,48x32 --output png:" +
                 still.string() + " --output hdmi:capture=" + still.string() + ",views=side,front");
    INFO(r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("View front: 64x36 rectilinear, yaw 30.00 pitch 0.00 hfov 60.00 deg") != std::string::npos);
    CHECK(r.out.find("Stitcher jobs a frame: 3 (panorama + views), 5888 output pixels (+187.5 % over the panorama)") !=
          std::string::npos);
    auto moved = camhead::image::readPng8(still / "view-front-0002.png");
    auto side = camhead::image::readPng8(still / "view-side-0002.png");
    REQUIRE((moved && side));
    CHECK((moved->width == 64 && moved->height == 36 && side->width == 48 && side->height == 32));
    CHECK(std::count(moved->samples.begin(), moved->samples.end(), 0) < std::ptrdiff_t(moved->samples.size() / 10));
    CHECK(fs::exists(still / "panorama-0002.png"));
    // hdmi:views=side,front: the monitor's bottom half holds the two views, side on the left.
    auto hdmi = camhead::image::readPng8(still / "hdmi-0002.png");
    REQUIRE(hdmi);
    const auto at = [&](int x, int y) { return &hdmi->samples[(std::size_t(y) * std::size_t(hdmi->width) + std::size_t(x)) * 3]; };
    const int quarter = hdmi->width / 4, below = hdmi->height * 3 / 4;
    CHECK(at(quarter, below)[0] + at(quarter, below)[1] + at(quarter, below)[2] > 30);
    CHECK(at(3 * quarter, below)[0] + at(3 * quarter, below)[1] + at(3 * quarter, below)[2] > 30);

    const auto dir = scratch("views-live");
    const auto sock = socketPath("views");
    Background daemon(small + scene + views + " --frames inf --control '" + sock + "' --control-allow-write --output png:" +
                          dir.string(),
                      dir / "log.txt", sock);
    REQUIRE(daemon.connect());
    waitForFrame(daemon);
    Json status = daemon.ask(R"({"cmd": "status"})");
    CHECK(status["views"] == Json::array({"front:0,0,60,64x36", "side:-90,10,40,48x32"}));
    REQUIRE(status["stitcher_jobs"].size() == 3);
    CHECK(status["stitcher_jobs"][1]["width"] == 64);
    CHECK(status["stitcher_jobs"][1]["ddr_write_bytes"] == 64 * 36 * 3);
    CHECK(status["stitcher_jobs"][2]["height"] == 32);
    // Refused: nothing moves.
    for (const char* bad : {R"({"cmd": "set", "view": "front 200,0,60"})", R"({"cmd": "set", "view": "back 0,0,60"})",
                            R"({"cmd": "set", "view": "front"})", R"({"cmd": "set", "view": 5})",
                            R"({"cmd": "set", "view": "front 30,0,60", "blend": "bogus"})"}) {
        INFO(bad);
        const Json reply = daemon.ask(bad);
        CHECK(reply["ok"] == false);
        CHECK(errorOf(reply).find(std::string(bad).find("blend") != std::string::npos ? "blend" : "view") != std::string::npos);
    }
    CHECK(daemon.ask(R"({"cmd": "status"})")["views"][0] == "front:0,0,60,64x36");
    // Moves in quick succession: each supersedes the one before (whose build ends on its own
    // thread, unused) or is refused busy while two superseded builds still run; only the last
    // accepted one may land, whatever order the builds finish in.
    for (const char* quick : {R"({"cmd": "set", "view": "front 10,0,60"})", R"({"cmd": "set", "view": "front 20,0,50"})",
                              R"({"cmd": "set", "view": "front -40,5,70"})", R"({"cmd": "set", "view": "front 25,0,60"})"}) {
        const Json reply = daemon.ask(quick);
        INFO(reply.dump());
        CHECK((reply["ok"] == true || errorOf(reply).find("superseded moves are still building") != std::string::npos));
    }
    Json set = daemon.ask(R"({"cmd": "set", "view": "front 30,0,60"})");
    for (int i = 0; i < 2400 && set["ok"] != true; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        set = daemon.ask(R"({"cmd": "set", "view": "front 30,0,60"})");
    }
    CHECK(set["ok"] == true);
    CHECK(set["view"] == "front:30,0,60,64x36");
    // Built in the background, in at a frame's start: status says it then; two frames more.
    for (int i = 0; i < 2400 && daemon.ask(R"({"cmd": "status"})")["views"][0] != "front:30,0,60,64x36"; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    CHECK(daemon.ask(R"({"cmd": "status"})")["views"][0] == "front:30,0,60,64x36");
    const auto before = daemon.ask(R"({"cmd": "status"})")["frame"].get<int>();
    for (int i = 0; i < 2400 && daemon.ask(R"({"cmd": "status"})")["frame"].get<int>() < before + 2; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    CHECK(daemon.stop() == 4);
    // The last frame's view (written at the end) is the moved view's, byte for byte; the other
    // view did not move.
    std::string last;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.path().filename().string().rfind("view-front-", 0) == 0)
            last = std::max(last, entry.path().string());
    REQUIRE(!last.empty());
    auto live = camhead::image::readPng8(last);
    auto liveSide = camhead::image::readPng8(std::string(last).replace(last.find("view-front-"), 11, "view-side-"));
    REQUIRE((live && liveSide));
    CHECK(live->samples == moved->samples);
    CHECK(liveSide->samples == side->samples);
}
