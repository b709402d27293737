// camhead-lut end to end: build -> info -> verify, a verify against another rig,
// usage errors (exit 2), and failing builds that leave no output behind.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path rigs = fs::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs";

struct Run {
    int status = -1; // exit status; -1 when the command did not exit normally
    std::string output; // stdout and stderr
};

std::string quote(const std::string& text)
{
    std::string out = "'";
    for (char c : text)
        out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

// camhead-lut with these (already quoted) arguments; through the emulator in a cross build.
Run lutTool(const std::string& args)
{
    const std::string emulator = CAMHEAD_LUT_EMULATOR;
    const std::string command = (emulator.empty() ? "" : emulator + " ") + quote(CAMHEAD_LUT) + " " + args + " 2>&1";
    Run run;
    FILE* pipe = ::popen(command.c_str(), "r");
    REQUIRE(pipe);
    char buffer[4096];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
        run.output.append(buffer, n);
    const int raw = ::pclose(pipe);
    run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    return run;
}

bool contains(const Run& run, const std::string& text)
{
    return run.output.find(text) != std::string::npos;
}

// A scratch folder, removed afterwards.
struct Scratch {
    Scratch()
    {
        static int counter = 0;
        dir = fs::temp_directory_path() /
              ("camhead-lut-cli-" + std::to_string(::getpid()) + "-" + std::to_string(++counter));
        fs::create_directories(dir);
    }
    ~Scratch() { fs::remove_all(dir); }
    std::string q(const std::string& name) const { return quote((dir / name).string()); }
    // Everything in the folder, so a stray temporary file shows up.
    std::vector<std::string> listing() const
    {
        std::vector<std::string> names;
        for (const auto& entry : fs::directory_iterator(dir))
            names.push_back(entry.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
    fs::path dir;
};

const std::string ring8 = quote((rigs / "ring8-imx219.json").string());
const std::string hemisphere = quote((rigs / "hemisphere49-vga.json").string());

std::string smallBuild(const Scratch& s, const std::string& out, const std::string& rig = ring8)
{
    return "build --rig " + rig + " --projection equirect --width 64 --height 32 --out " + s.q(out);
}

} // namespace

TEST_CASE("camhead-lut build, info and verify round trip", "[lut][cli]")
{
    Scratch s;
    const auto built = lutTool(smallBuild(s, "ring.lut") + " --report " + s.q("ring.json"));
    INFO(built.output);
    REQUIRE(built.status == 0);
    CHECK(contains(built, "64x32 equirect, gaussian, K=2"));
    REQUIRE(fs::exists(s.dir / "ring.lut"));
    CHECK(fs::file_size(s.dir / "ring.lut") == 384u + 64u * 32u * 2u * 8u); // header (8 cameras) + entries
    {
        std::ifstream in(s.dir / "ring.json");
        const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        CHECK(report.find("\"position_error_px\"") != std::string::npos);
        CHECK(report.find("\"interpolated_contributions\"") != std::string::npos);
    }

    const auto info = lutTool("info " + s.q("ring.lut"));
    INFO(info.output);
    CHECK(info.status == 0);
    CHECK(contains(info, "camhead LUT v1, 64x32 equirect"));
    CHECK(contains(info, "cameras (8):"));
    CHECK(contains(info, "cam7  1640x1232"));

    const auto json = lutTool("info " + s.q("ring.lut") + " --json");
    CHECK(json.status == 0);
    CHECK(contains(json, "\"k\": 2"));

    const auto verified = lutTool("verify " + s.q("ring.lut") + " --rig " + ring8);
    INFO(verified.output);
    CHECK(verified.status == 0);
    CHECK(contains(verified, "matches"));
    CHECK(contains(verified, "(4096 contributions)"));
    CHECK(s.listing() == std::vector<std::string>{"ring.json", "ring.lut"});
}

TEST_CASE("camhead-lut build --lut-format v2: info, verify against the rig and against v1", "[lut][cli][mesh]")
{
    Scratch s;
    REQUIRE(lutTool(smallBuild(s, "v1.lut")).status == 0);
    const auto built = lutTool(smallBuild(s, "v2.lut") + " --lut-format v2 --report " + s.q("v2.json"));
    INFO(built.output);
    REQUIRE(built.status == 0);
    CHECK(contains(built, "K=2, v2, "));
    CHECK(contains(built, "mesh position error max"));
    {
        std::ifstream in(s.dir / "v2.json");
        const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        CHECK(report.find("\"format_version\": 2") != std::string::npos);
        CHECK(report.find("\"p99\"") != std::string::npos);
        CHECK(report.find("\"sampled_position_error_px\"") != std::string::npos);
    }
    CHECK(fs::file_size(s.dir / "v2.lut") < fs::file_size(s.dir / "v1.lut"));
    const auto info = lutTool("info " + s.q("v2.lut"));
    INFO(info.output);
    CHECK(info.status == 0);
    CHECK(contains(info, "camhead LUT v2, 64x32 equirect"));
    CHECK(contains(info, "position_error_px: {max: "));
    const auto verified = lutTool("verify " + s.q("v2.lut") + " --rig " + ring8 + " --against " + s.q("v1.lut"));
    INFO(verified.output);
    CHECK(verified.status == 0);
    CHECK(contains(verified, "matches"));
    CHECK(contains(verified, "against_v1: {"));
    CHECK(lutTool("verify " + s.q("v2.lut") + " --rig " + ring8 + " --json").output.find("\"format_version\": 2") !=
          std::string::npos);
    // Usage errors.
    CHECK(lutTool(smallBuild(s, "x.lut") + " --lut-format v3").status == 2);
    CHECK(lutTool(smallBuild(s, "x.lut") + " --lut-format v2 --tile 24").status == 2);
    CHECK(lutTool(smallBuild(s, "x.lut") + " --tile 32").status == 2);
    const auto tooWide = lutTool("build --rig " + ring8 + " --projection equirect --width 4104 --height 32 --out " +
                                 s.q("x.lut") + " --lut-format v2");
    CHECK(tooWide.status == 2);
    CHECK(contains(tooWide, "4096x2048 maximum"));
    CHECK_FALSE(std::filesystem::exists(s.dir / "x.lut"));
    CHECK(lutTool("verify " + s.q("v1.lut") + " --rig " + ring8 + " --against " + s.q("v1.lut")).status == 2);
    // Another rig's v2 LUT does not verify.
    const auto other = lutTool("verify " + s.q("v2.lut") + " --rig " + quote((rigs / "ring4-mixed-320.json").string()));
    CHECK(other.status == 1);
}

TEST_CASE("camhead-lut verify against another rig fails on the calibration hash", "[lut][cli]")
{
    Scratch s;
    REQUIRE(lutTool(smallBuild(s, "ring.lut")).status == 0);
    const auto run = lutTool("verify " + s.q("ring.lut") + " --rig " + hemisphere);
    INFO(run.output);
    CHECK(run.status == 1);
    CHECK(contains(run, "camhead-lut: mismatch: "));
    CHECK(contains(run, "ring.lut was built from calibration "));
}

TEST_CASE("camhead-lut verify notices a LUT edited behind its CRCs", "[lut][cli]")
{
    Scratch s;
    REQUIRE(lutTool(smallBuild(s, "ring.lut")).status == 0);
    {
        std::fstream f(s.dir / "ring.lut", std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(384 + 8 * 1000);
        f.put('\x55');
    }
    const auto run = lutTool("verify " + s.q("ring.lut") + " --rig " + ring8);
    INFO(run.output);
    CHECK(run.status == 1);
    CHECK(contains(run, "entries CRC32 mismatch"));
}

TEST_CASE("camhead-lut usage errors exit 2 with a message", "[lut][cli]")
{
    Scratch s;
    struct Case {
        std::string args, message;
    };
    const Case cases[] = {
        {smallBuild(s, "a.lut") + " --bogus 3", "camhead-lut: unknown option --bogus"},
        {"build --projection equirect --width 64 --height 32 --out " + s.q("a.lut"), "camhead-lut: --rig is required"},
        {"build --rig " + ring8 + " --projection equirect --width abc --height 32 --out " + s.q("a.lut"),
         "camhead-lut: --width: abc is not an integer from 1 to 65535"},
        // Integers are whole decimal numbers: 1e3 was read as 1000.
        {"build --rig " + ring8 + " --projection equirect --width 1e3 --height 32 --out " + s.q("a.lut"),
         "camhead-lut: --width: 1e3 is not an integer from 1 to 65535"},
        {"build --rig " + ring8 + " --projection equirect --width 64.0 --height 32 --out " + s.q("a.lut"),
         "camhead-lut: --width: 64.0 is not an integer from 1 to 65535"},
        {"build --rig " + ring8 + " --projection equirect --width 0 --height 32 --out " + s.q("a.lut"),
         "camhead-lut: --width: 0 is not an integer from 1 to 65535"},
        {"build --rig " + ring8 + " --projection mercator --width 64 --height 32 --out " + s.q("a.lut"),
         "--projection: \"mercator\" is not equirect, cpd, cylinder or rectilinear"},
        {smallBuild(s, "a.lut") + " --max-cameras 5", "--max-cameras: 5 is not an integer from 1 to 4"},
        {smallBuild(s, "a.lut") + " --format json", "--format: \"json\" is not camhead, opencv, kalibr or surround360"},
        {"build --rig " + ring8 + " --projection equirect --width 64 --height 32 --out", "--out needs a value"},
        {"info", "info takes one LUT file"},
        {"verify " + s.q("a.lut"), "--rig is required"},
        {"frobnicate", "unknown command \"frobnicate\""},
        {"", "missing command"},
    };
    for (const auto& c : cases) {
        const auto run = lutTool(c.args);
        INFO(c.args << "\n" << run.output);
        CHECK(run.status == 2);
        CHECK(contains(run, c.message));
        CHECK(contains(run, "usage:"));
    }
    CHECK(s.listing().empty()); // no usage error wrote anything
}

TEST_CASE("camhead-lut --help exits 0", "[lut][cli]")
{
    for (const char* help : {"--help", "build --help", "info -h", "verify --help"}) {
        const auto run = lutTool(help);
        INFO(help);
        CHECK(run.status == 0);
        CHECK(contains(run, "camhead-lut build --rig FILE"));
    }
}

TEST_CASE("a failing camhead-lut build leaves no output file", "[lut][cli]")
{
    Scratch s;
    SECTION("a rig that does not load")
    {
        std::ofstream(s.dir / "broken.json") << "{\"schema\": \"camhead-rig/1\", \"name\": ";
        const auto run = lutTool(smallBuild(s, "a.lut", s.q("broken.json")));
        INFO(run.output);
        CHECK(run.status == 1);
        CHECK(contains(run, "not valid JSON"));
        CHECK(s.listing() == std::vector<std::string>{"broken.json"});
    }
    SECTION("a longitude range that is not a range: a usage error, before anything is built")
    {
        const auto run = lutTool(smallBuild(s, "a.lut") + " --lon-range 10,-10");
        INFO(run.output);
        CHECK(run.status == 2);
        CHECK(contains(run, "--lon-range: 10,-10: MIN,MAX with MIN below MAX"));
        CHECK(s.listing().empty());
    }
    SECTION("an output that is a directory is refused and leaves no temporary behind")
    {
        fs::create_directories(s.dir / "taken.lut"); // a directory where the LUT should go
        const auto run = lutTool(smallBuild(s, "taken.lut"));
        INFO(run.output);
        CHECK(run.status == 1);
        CHECK(contains(run, "taken.lut: is not a regular file (a directory, device, FIFO or socket): not replaced"));
        CHECK(s.listing() == std::vector<std::string>{"taken.lut"});
        CHECK(fs::is_empty(s.dir / "taken.lut"));
    }
    SECTION("an earlier LUT survives a failed rebuild byte for byte")
    {
        REQUIRE(lutTool(smallBuild(s, "a.lut")).status == 0);
        std::ifstream before(s.dir / "a.lut", std::ios::binary);
        std::ostringstream original;
        original << before.rdbuf();
        const auto run = lutTool(smallBuild(s, "a.lut") + " --sigma-d 0.5"); // refused by the builder
        INFO(run.output);
        CHECK(run.status == 1);
        CHECK(contains(run, "sigma_d"));
        std::ifstream after(s.dir / "a.lut", std::ios::binary);
        std::ostringstream now;
        now << after.rdbuf();
        CHECK(now.str() == original.str());
        CHECK(s.listing() == std::vector<std::string>{"a.lut"});
    }
}

TEST_CASE("camhead-lut build warns when the rig has more cameras than the design", "[lut][cli]")
{
    Scratch s;
    const auto warned = lutTool(smallBuild(s, "a.lut", hemisphere) + " --max-design-cameras 8");
    INFO(warned.output);
    CHECK(warned.status == 0);
    CHECK(contains(warned, "camhead-lut: warning: rig \"hemisphere49-vga\" has 49 cameras, more than the 8"));
    CHECK(fs::exists(s.dir / "a.lut"));

    const auto quiet = lutTool(smallBuild(s, "b.lut") + " --max-design-cameras 8");
    INFO(quiet.output);
    CHECK(quiet.status == 0);
    CHECK_FALSE(contains(quiet, "warning"));

    const auto bad = lutTool(smallBuild(s, "c.lut") + " --max-design-cameras 0");
    CHECK(bad.status == 2);
    CHECK(contains(bad, "--max-design-cameras: 0 is not an integer from 1 to 63"));
}

TEST_CASE("camhead-lut build refuses a LUT beyond the documented maximum before allocating", "[lut][cli]")
{
    Scratch s;
    const auto run = lutTool("build --rig " + ring8 + " --projection equirect --width 65535 --height 65535 --out " +
                             s.q("a.lut"));
    INFO(run.output);
    CHECK(run.status == 2);
    CHECK(contains(run, "camhead-lut: --width/--height: 65535x65535 with K=2 needs 65534 MiB of LUT entries, "
                        "more than the 1024 MiB maximum"));
    CHECK(s.listing().empty());
}

TEST_CASE("camhead-lut info on a file that never ends is refused before reading", "[lut][cli]")
{
    const auto run = lutTool("info /dev/zero");
    INFO(run.output);
    CHECK(run.status == 1);
    CHECK(contains(run, "/dev/zero: a device, not a regular file"));
}

TEST_CASE("camhead-lut info on a FIFO is refused instead of blocking in open()", "[lut][cli]")
{
    const auto fifo = std::filesystem::temp_directory_path() /
                      ("camhead-lut-fifo-" + std::to_string(::getpid()));
    std::filesystem::remove(fifo);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    const auto run = lutTool("info " + fifo.string());
    std::filesystem::remove(fifo);
    INFO(run.output);
    CHECK(run.status == 1);
    CHECK(contains(run, fifo.string() + ": a FIFO, not a regular file"));
}

TEST_CASE("camhead-lut human output rounds, --json keeps full precision", "[lut][cli]")
{
    Scratch s;
    const auto built = lutTool(smallBuild(s, "ring.lut"));
    INFO(built.output);
    REQUIRE(built.status == 0);
    CHECK(contains(built, "33152 bytes (16.188 per pixel)")); // 33152 / 2048 = 16.1875
    const auto info = lutTool("info " + s.q("ring.lut"));
    INFO(info.output);
    CHECK(contains(info, "  bytes_per_pixel: 16.188\n"));
    CHECK(contains(info, "lon_min: -180"));
    CHECK_FALSE(contains(info, "16.1875"));
    const auto json = lutTool("info " + s.q("ring.lut") + " --json");
    CHECK(contains(json, "\"bytes_per_pixel\": 16.1875"));
}

TEST_CASE("camhead-lut --version prints the shared version text", "[lut][cli]")
{
    const auto run = lutTool("--version");
    CHECK(run.status == 0);
    CHECK(run.output.rfind("camhead-lut ", 0) == 0);
    CHECK(contains(run, "(git "));
    CHECK(contains(run, "PL design panohead id "));
}

TEST_CASE("camhead-lut --json failures are one JSON object on stdout", "[lut][cli]")
{
    // info /dev/zero --json printed nothing on stdout (the error went to stderr only).
    auto run = lutTool("info /dev/zero --json 2>/dev/null");
    INFO(run.output);
    CHECK(run.status == 1);
    CHECK(run.output ==
          "{\"error\":\"invalid-argument: /dev/zero: a device, not a regular file\",\"exit\":1,\"ok\":false}\n");
    run = lutTool("info --json 2>/dev/null");
    CHECK(run.status == 2);
    CHECK(run.output == "{\"error\":\"info takes one LUT file\",\"exit\":2,\"ok\":false}\n");
}

TEST_CASE("camhead-lut build --lat-range: degrees, auto from the rig, usage errors", "[lut][cli]")
{
    Scratch s;
    SECTION("refusals are usage errors (exit 2) that name the flag, and write nothing")
    {
        const std::vector<std::pair<std::string, std::string>> refused{
            {"10,-10", "MIN must be below MAX"},
            {"10,10", "MIN must be below MAX"},
            {"-95,10", "within -90..90"},
            {"-10,90.5", "within -90..90"},
            {"low,10", "is not a number"},
            {"10", "expected 2 comma-separated numbers"},
            {"1,2,3", "expected 2 comma-separated numbers"},
            {"auto,10", "is not a number"},
        };
        for (const auto& [range, message] : refused) {
            const auto run = lutTool(smallBuild(s, "a.lut") + " --lat-range " + quote(range));
            INFO(range << ": " << run.output);
            CHECK(run.status == 2);
            CHECK(contains(run, "--lat-range"));
            CHECK(contains(run, message));
        }
        auto run = lutTool("build --rig " + ring8 + " --projection cylinder --width 64 --height 32 --lat-range -90,10 --out " + s.q("a.lut"));
        INFO(run.output);
        CHECK(run.status == 2);
        CHECK(contains(run, "a cylinder cannot reach the poles"));
        run = lutTool("build --rig " + ring8 + " --projection rectilinear --width 64 --height 32 --lat-range -10,10 --out " + s.q("a.lut"));
        CHECK(run.status == 2);
        CHECK(contains(run, "--lat-range applies to equirect, cpd and cylinder"));
        // The hemisphere sees the zenith: auto cannot make a cylinder of it.
        run = lutTool("build --rig " + hemisphere + " --projection cylinder --width 64 --height 32 --lat-range auto --out " + s.q("a.lut"));
        CHECK(run.status == 2);
        CHECK(contains(run, "sees a pole"));
        CHECK(s.listing().empty());
    }
    SECTION("MIN,MAX in degrees lands in the header, and verify rebuilds it")
    {
        const auto run = lutTool(smallBuild(s, "band.lut") + " --lat-range -35.5,42");
        INFO(run.output);
        REQUIRE(run.status == 0);
        const auto info = lutTool("info --json " + s.q("band.lut"));
        INFO(info.output);
        CHECK(contains(info, "\"lat_min\": -35.5"));
        CHECK(contains(info, "\"lat_max\": 42.0"));
        CHECK(lutTool("verify " + s.q("band.lut") + " --rig " + ring8).status == 0);
    }
    SECTION("auto prints the band it chose and builds over it")
    {
        const auto run = lutTool(smallBuild(s, "auto.lut") + " --lat-range auto");
        INFO(run.output);
        REQUIRE(run.status == 0);
        CHECK(contains(run, "latitude range (auto, from rig ring8-imx219): -"));
        const auto at = run.output.find("): ");
        REQUIRE(at != std::string::npos);
        double low = 0, high = 0;
        REQUIRE(std::sscanf(run.output.c_str() + at + 3, "%lf to %lf degrees", &low, &high) == 2);
        CHECK(low < -20);
        CHECK(high > 20);
        CHECK(high < 90); // a ring does not see the poles
        const auto info = lutTool("info --json " + s.q("auto.lut"));
        INFO(info.output);
        const auto key = info.output.find("\"lat_max\": ");
        REQUIRE(key != std::string::npos);
        CHECK(std::strtod(info.output.c_str() + key + 11, nullptr) == Approx(high).margin(0.0005)); // printed to 3 decimals
        CHECK(lutTool("verify " + s.q("auto.lut") + " --rig " + ring8).status == 0);
    }
    SECTION("without the flag, or with the full sphere spelled out, the bytes are the same")
    {
        REQUIRE(lutTool(smallBuild(s, "default.lut")).status == 0);
        REQUIRE(lutTool(smallBuild(s, "sphere.lut") + " --lat-range -90,90").status == 0);
        auto read = [&](const std::string& name) {
            std::ifstream in(s.dir / name, std::ios::binary);
            return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        };
        CHECK(read("default.lut") == read("sphere.lut"));
        // And the same bytes as before --lat-range existed: the fuzz seed was built by an older
        // camhead-lut with these very arguments (16x8 cpd, gaussian, K=2).
        REQUIRE(lutTool("build --rig " + ring8 + " --projection cpd --width 16 --height 8 --out " + s.q("seed.lut")).status == 0);
        std::ifstream seed(fs::path(CAMHEAD_SOURCE_DIR) / "tests/fuzz/seeds/lut/ring8-16x8.lut", std::ios::binary);
        REQUIRE(seed);
        CHECK(read("seed.lut") == std::string((std::istreambuf_iterator<char>(seed)), std::istreambuf_iterator<char>()));
    }
}
