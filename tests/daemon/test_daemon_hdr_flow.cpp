// camheadd --hdr/--hdr-ratio/--tonemap (issue 6) and --flow (issue 11) end to end on a small emu-ring8.
#include "small_ring.hpp"

#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

using Json = nlohmann::json;
namespace fs = std::filesystem;
using namespace camhead::test;

namespace {

const fs::path sourceDir = CAMHEAD_SOURCE_DIR;
const fs::path hdrDir = fs::path(CAMHEAD_DATA_DIR) / "hdr";


// Width and height from a PNG's IHDR.
std::pair<int, int> pngSize(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    unsigned char header[24] = {};
    in.read(reinterpret_cast<char*>(header), sizeof header);
    REQUIRE(in);
    auto be = [&](int at) { return int(header[at]) << 24 | int(header[at + 1]) << 16 | int(header[at + 2]) << 8 | int(header[at + 3]); };
    return {be(16), be(20)};
}

} // namespace

TEST_CASE("camheadd: bad --hdr, --hdr-ratio, --tonemap and --flow values are usage errors naming the flag")
{
    const auto dir = scratch("hdr-flags");
    for (const auto& [args, expected] : std::initializer_list<std::pair<std::string, std::string>>{
             {"--hdr sometimes", "--hdr takes off or pairs, got 'sometimes'"},
             {"--hdr-ratio 0", "--hdr-ratio takes a ratio 1..256 (4, 8), adaptive or coverage, got '0'"},
             {"--hdr-ratio fast", "--hdr-ratio takes a ratio 1..256 (4, 8), adaptive or coverage, got 'fast'"},
             {"--tonemap filmic", "--tonemap takes clip, reinhard or log, got 'filmic'"},
             {"--flow yes", "--flow takes on or off, got 'yes'"},
             {"--hdr", "--hdr needs a value"}}) {
        INFO(args);
        auto r = run("--board emu-ring8 " + args);
        CHECK(r.code == 2);
        CHECK(r.out.find(expected) != std::string::npos);
    }
    std::ofstream(dir / "bad.json") << R"({"board": "emu-ring8", "tonemap": "aces"})";
    auto r = run("--config " + (dir / "bad.json").string());
    CHECK(r.code == 2);
    CHECK(r.out.find("key 'tonemap': takes clip, reinhard or log, got 'aces'") != std::string::npos);
    // The keys work from the config file too, and the help names them.
    std::ofstream(dir / "good.json") << R"({"board": "emu-ring8", "hdr": "pairs", "hdr-ratio": 8, "tonemap": "log", "flow": "on"})";
    r = run("--config " + (dir / "good.json").string() + " --help");
    CHECK(r.code == 0);
    for (const char* flag : {"--hdr off|pairs", "--hdr-ratio N|adaptive", "--tonemap clip|reinhard|log", "--flow on|off"})
        CHECK(r.out.find(flag) != std::string::npos);
}

TEST_CASE("camheadd --hdr pairs against --ae global --hdr off on an HDR map: clipped fractions, stops, classes")
{
    const auto dir = scratch("hdr-pairs");
    const auto board = smallRing(dir);
    const std::string scene = (hdrDir / "courtyard.exr").string();
    const std::string common = " --board " + board.string() + " --bsp-dir " + (sourceDir / "bsp").string() +
                               " --scene " + scene + " --size 128x64 --no-noise --frames 12 --ae global" +
                               " --lut-cache " + (dir / "lut-cache").string();
    auto ldr = run(common + " --hdr off --stats-json " + (dir / "ldr.json").string());
    INFO(ldr.out);
    REQUIRE(ldr.code == 0);
    auto hdr = run(common + " --hdr pairs --hdr-ratio 8 --tonemap reinhard --stats-json " + (dir / "hdr.json").string());
    INFO(hdr.out);
    REQUIRE(hdr.code == 0);
    CHECK(hdr.out.find("HDR pairs: ") != std::string::npos);
    const Json a = readJson(dir / "ldr.json"), b = readJson(dir / "hdr.json");
    for (const auto* s : {&a, &b})
        for (const char* key : {"clipped_high_fraction", "clipped_low_fraction", "dynamic_range_stops"})
            REQUIRE((*s)[key].is_number());
    const double clipLdr = a["clipped_high_fraction"].get<double>(), clipHdr = b["clipped_high_fraction"].get<double>();
    const double stopsLdr = a["dynamic_range_stops"].get<double>(), stopsHdr = b["dynamic_range_stops"].get<double>();
    std::printf("courtyard.exr 128x64, 12 frames: clipped_high_fraction %.4f (--ae global --hdr off) -> %.4f "
                "(--hdr pairs --hdr-ratio 8); clipped_low_fraction %.4f -> %.4f; dynamic_range_stops %.2f -> %.2f\n",
                clipLdr, clipHdr, a["clipped_low_fraction"].get<double>(), b["clipped_low_fraction"].get<double>(),
                stopsLdr, stopsHdr);
    CHECK(clipLdr > 0);
    // Issue 6 wants fewer saturated pixels with pairs: the short class holds
    // the highlights for the whole head (0.0109 -> 0.0018 here). Metered on
    // the usual percentile of its own cameras it sat above the LDR exposure,
    // and the highlights the long cameras saw beside it clipped in both
    // (0.0213).
    CHECK(clipHdr < 0.5 * clipLdr);
    // What pairs does deliver: the shadows come out of the noise floor and
    // more stops are captured.
    CHECK(b["clipped_low_fraction"].get<double>() < 0.5 * a["clipped_low_fraction"].get<double>());
    CHECK(stopsHdr > stopsLdr + 2);
    CHECK(a["hdr"] == "off");
    CHECK(b["hdr"] == "pairs");
    CHECK(b["tonemap"] == "reinhard");
    CHECK(b["hdr_ratio"].get<double>() == Approx(8));
    // The daemon's camera entries keep their fields and gain an exposure class;
    // with pairs both classes are there and long/short exposures differ by the ratio.
    REQUIRE(b["cameras"].size() == 8);
    std::set<std::string> classes;
    double longTotal = 0, shortTotal = 0;
    for (const auto& c : b["cameras"]) {
        for (const char* key : {"slot", "state", "exposure_us", "gain", "frames", "errors", "exposure_class"})
            CHECK(c.contains(key));
        classes.insert(c["exposure_class"].get<std::string>());
        const double total = c["exposure_us"].get<double>() * c["gain"].get<double>();
        (c["exposure_class"] == "short" ? shortTotal : longTotal) = total;
    }
    CHECK(classes == std::set<std::string>{"long", "short"});
    REQUIRE(shortTotal > 0);
    CHECK(longTotal / shortTotal == Approx(8).epsilon(0.1));
    for (const auto& c : a["cameras"])
        CHECK(c["exposure_class"] == "long");

    // A camera absent at probe is left out of the LUT; the others keep both classes.
    auto degraded = run(common + " --frames 3 --hdr pairs --inject sensor-nack:2 --stats-json " +
                        (dir / "degraded.json").string());
    INFO(degraded.out);
    CHECK(degraded.code == 3);
    CHECK(degraded.out.find("warning: exposure") == std::string::npos);
    const Json d = readJson(dir / "degraded.json");
    std::set<std::string> upClasses;
    for (const auto& c : d["cameras"])
        if (c["state"] == "up")
            upClasses.insert(c["exposure_class"].get<std::string>());
    CHECK(upClasses == std::set<std::string>{"long", "short"});
}

namespace {

// A camhead-calib response file whose curve is a power law above a black level: code z of
// 0..levels-1 exposes ((z + 0.5 - black) / (levels - black))^gamma (a floor below black), g(z)
// its log less g(levels / 2).
std::string powerResponse(int levels, double black, double gamma)
{
    auto exposureLog = [&](int z) { return gamma * std::log(std::max(z + 0.5 - black, 0.25) / (levels - black)); };
    Json g = Json::array();
    for (int z = 0; z < levels; ++z)
        g.push_back(exposureLog(z) - exposureLog(levels / 2));
    return Json{{"format", "camhead-response"}, {"version", 1}, {"levels", levels}, {"lambda", 50},
                {"g", Json::array({g, g, g})}}.dump();
}

double meanSample(const fs::path& png)
{
    auto image = camhead::image::readPng8(png);
    REQUIRE(image);
    double sum = 0;
    for (auto v : image->samples)
        sum += v;
    return sum / double(image->samples.size());
}

} // namespace

TEST_CASE("camheadd --response: the HDR merge inverts the file's curve; a bad file or no --hdr pairs is a usage error")
{
    const auto dir = scratch("hdr-response");
    // The receivers' black level, 64 of 1023 codes, is 16 of the curve's 256.
    std::ofstream(dir / "gamma.json") << powerResponse(256, 16, 2.2);
    std::ofstream(dir / "flat.json") << powerResponse(256, 16, 1.0);
    std::ofstream(dir / "bad.json") << R"({"format": "camhead-response", "version": 1, "levels": 256, "g": []})";
    std::ofstream(dir / "falling.json") << powerResponse(256, 16, -1.0); // more light, lower code
    std::ofstream(dir / "flat-curve.json") << powerResponse(256, 16, 0.0);
    std::ofstream(dir / "huge.json") << powerResponse(256, 16, 1e300 / 2000);
    for (const auto& [args, expected] : std::initializer_list<std::pair<std::string, std::string>>{
             {"--hdr pairs --response " + (dir / "missing.json").string(), "--response cannot read"},
             {"--hdr pairs --response " + (dir / "bad.json").string(), "--response takes a response file of camhead-calib response"},
             {"--hdr pairs --response " + (dir / "falling.json").string(), "the curve falls at code"},
             {"--hdr pairs --response " + (dir / "flat-curve.json").string(), "the curve is flat"},
             {"--hdr pairs --response " + (dir / "huge.json").string(), "not a number within +-64"},
             {"--response " + (dir / "gamma.json").string(), "--response needs --hdr pairs"}}) {
        INFO(args);
        auto r = run("--board emu-ring8 --frames 1 " + args);
        CHECK(r.code == 2);
        CHECK(r.out.find(expected) != std::string::npos);
    }
    const auto board = smallRing(dir);
    const std::string common = " --board " + board.string() + " --scene " + (hdrDir / "courtyard.exr").string() +
                               " --size 128x64 --no-noise --frames 2 --hdr pairs --lut-cache " + (dir / "lut-cache").string();
    std::map<std::string, double> mean;
    for (const char* name : {"linear", "flat", "gamma"}) {
        fs::create_directories(dir / name);
        const std::string response = std::string(name) == "linear" ? "" : " --response " + (dir / (std::string(name) + ".json")).string();
        auto r = run(common + response + " --output png:" + (dir / name).string());
        INFO(r.out);
        REQUIRE(r.code == 0);
        mean[name] = meanSample(dir / name / "panorama-0002.png");
    }
    std::printf("--response on courtyard.exr 128x64: mean 8-bit sample %.2f (linear path), %.2f (curve "
                "linear above black), %.2f (curve ^2.2 above black)\n", mean["linear"], mean["flat"], mean["gamma"]);
    // A linear curve above the black level is the linear path but for the curve's 8-bit steps.
    CHECK(mean["flat"] == Approx(mean["linear"]).epsilon(0.05));
    // Codes read as ^2.2 radiance: every mid-tone is darker than the linear reading of it.
    CHECK(mean["gamma"] < 0.8 * mean["flat"]);
}

TEST_CASE("camheadd --flow on: flow pictures next to the panoramas and near-zero magnitude on a static scene")
{
    const auto dir = scratch("flow");
    const auto board = smallRing(dir);
    auto r = run(" --board " + board.string() + " --bsp-dir " + (sourceDir / "bsp").string() + " --scene " +
                 (hdrDir / "studio.exr").string() + " --size 128x64 --no-noise --frames 5 --snapshot-every 2" +
                 " --flow on --output png:" + (dir / "png").string() + " --lut-cache " + (dir / "lut-cache").string() +
                 " --stats-json " + (dir / "stats.json").string());
    INFO(r.out);
    REQUIRE(r.code == 0);
    // Same cadence as the panoramas: every 2nd frame and the last.
    for (const char* frame : {"0002", "0004", "0005"})
        for (const char* prefix : {"panorama-", "flow-", "flowmag-"}) {
            const auto file = dir / "png" / (std::string(prefix) + frame + ".png");
            INFO(file);
            REQUIRE(fs::exists(file));
            const auto size = pngSize(file);
            if (std::string(prefix) == "panorama-") {
                CHECK(size == std::pair{128, 64});
            } else { // the flow picture and, below it, its key (colour wheel or scale bar)
                CHECK(size.first >= 128);
                CHECK(size.second > 64);
            }
        }
    CHECK_FALSE(fs::exists(dir / "png" / "flow-0003.png"));
    const Json stats = readJson(dir / "stats.json");
    REQUIRE(stats.contains("flow"));
    const auto& flow = stats["flow"];
    CHECK(flow["frames"] == 5);
    CHECK(flow["grid"] == Json::array({4, 2}));
    REQUIRE(flow["region_mean_magnitude"].size() == 8);
    std::printf("static studio.exr 128x64, 5 frames: flow mean magnitude %.5f px/frame, regions %s\n",
                flow["mean_magnitude"].get<double>(), flow["region_mean_magnitude"].dump().c_str());
    CHECK(flow["mean_magnitude"].get<double>() < 0.05);
    for (const auto& m : flow["region_mean_magnitude"])
        CHECK(m.get<double>() < 0.05);
    // Without --flow there is no flow entry and no flow picture.
    const auto off = scratch("flow-off");
    r = run(" --board " + board.string() + " --bsp-dir " + (sourceDir / "bsp").string() +
            " --size 128x64 --no-noise --frames 1 --output png:" + (off / "png").string() + " --lut-cache " +
            (dir / "lut-cache").string() + " --stats-json " + (off / "stats.json").string());
    REQUIRE(r.code == 0);
    CHECK_FALSE(readJson(off / "stats.json").contains("flow"));
    CHECK_FALSE(fs::exists(off / "png" / "flow-0001.png"));
    CHECK(fs::exists(off / "png" / "panorama-0001.png"));
}
