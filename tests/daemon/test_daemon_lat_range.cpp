// camheadd --lat-range: MIN,MAX and auto on emu-ring8, the config key, usage errors before bring-up.
#include "camheadd_run.hpp"

#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {

using namespace camhead::test;

const std::string scene = std::string(CAMHEAD_DATA_DIR) + "/scenes/pannellum_examplepano.jpg";
const std::string quick = " --board emu-ring8 --size 128x64 --no-noise --scene " + scene;

unsigned long long uncoveredOf(const Run& r)
{
    const auto at = r.out.find(" uncovered pixels");
    REQUIRE(at != std::string::npos);
    const auto start = r.out.rfind(' ', at - 1);
    return std::stoull(r.out.substr(start + 1, at - start - 1));
}

// Rows of the panorama whose every sample is 0.
int blackRows(const camhead::image::Image8& image)
{
    int rows = 0;
    for (int v = 0; v < image.height; ++v) {
        bool black = true;
        for (int i = 0; i < image.width * image.channels && black; ++i)
            black = image.samples[std::size_t(v * image.width * image.channels + i)] == 0;
        rows += black ? 1 : 0;
    }
    return rows;
}

camhead::image::Image8 lastPanorama(const fs::path& dir)
{
    fs::path newest;
    for (const auto& entry : fs::directory_iterator(dir))
        if (entry.path().extension() == ".png" && entry.path().filename().string().rfind("pano", 0) == 0)
            newest = std::max(newest, entry.path());
    REQUIRE(!newest.empty());
    auto image = camhead::image::readPng8(newest);
    REQUIRE(image);
    return *image;
}

} // namespace

TEST_CASE("camheadd --lat-range: refusals are usage errors before bring-up")
{
    const std::vector<std::pair<std::string, std::string>> refused{
        {"10,-10", "MIN below MAX"},  {"5,5", "MIN below MAX"},     {"-91,0", "within -90..90"},
        {"0,95", "within -90..90"},   {"north,10", "two numbers"},  {"10", "two numbers"},
        {"1,2,3", "two numbers"},     {"' 1,2'", "two numbers"},    {"nan,1", "two numbers"},
        {"AUTO", "two numbers"},
        // no camera of ring8-imx219 (about -50..50 degrees) sees these: black panoramas
        {"80,90", "no camera sees these latitudes"}, {"-90,-60", "no camera sees these latitudes"},
        // overlaps the band (about -49.8..49.8) by less than the 1024-row default's top row centre
        {"49.79,90", "no camera sees these latitudes"},
    };
    for (const auto& [range, message] : refused) {
        const auto r = run("--board emu-ring8 --frames 1 --lat-range " + range);
        INFO(range << ": " << r.out);
        CHECK(r.code == 2);
        CHECK(r.out.find("--lat-range") != std::string::npos);
        CHECK(r.out.find(message) != std::string::npos);
        CHECK(r.out.find("PL design id") == std::string::npos); // refused before the platform opens
        CHECK(r.out.find("Streaming") == std::string::npos);
    }
    // A range partly outside the cameras' band streams, and says which rows stay black.
    auto r = run("--board emu-ring8 --frames 0 --lat-range -90,30");
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(r.out.find("warning: --lat-range -90.000,30.000: 343 of 1024 rows are outside the cameras' band and stay "
                     "black: rig ring8-imx219 sees latitudes -") != std::string::npos);
    r = run("--board emu-ring8 --frames 1 --projection cylinder --lat-range -90,20");
    INFO(r.out);
    CHECK(r.code == 2);
    CHECK(r.out.find("a cylinder cannot reach the poles") != std::string::npos);
    // The config file takes the same key, and names it.
    const auto dir = scratch("lat-range-config");
    std::ofstream(dir / "bad.json") << R"({"board": "emu-ring8", "lat-range": "30,20"})";
    r = run("--config " + (dir / "bad.json").string());
    CHECK(r.code == 2);
    CHECK(r.out.find("key 'lat-range'") != std::string::npos);
    CHECK(run("--help").out.find("--lat-range MIN,MAX|auto") != std::string::npos);
}

TEST_CASE("camheadd --lat-range auto on emu-ring8: the band printed, no black rows, fewer uncovered pixels")
{
    const auto dir = scratch("lat-range-auto");
    const std::string common = quick + " --frames 1 --lut-cache " + (dir / "cache").string();
    const auto full = run(common + " --output png:" + (dir / "full").string());
    INFO(full.out);
    REQUIRE(full.code == 0);
    CHECK(full.out.find("Latitude range") == std::string::npos); // nothing new without the flag
    CHECK(full.out.find("-lat") == std::string::npos);            // nor in the LUT cache's name
    const auto band = run(common + " --lat-range auto --output png:" + (dir / "band").string());
    INFO(band.out);
    REQUIRE(band.code == 0);
    const auto at = band.out.find("Latitude range (auto, from rig ring8-imx219): ");
    REQUIRE(at != std::string::npos);
    double low = 0, high = 0;
    REQUIRE(std::sscanf(band.out.c_str() + at + 46, "%lf to %lf degrees", &low, &high) == 2);
    CHECK(low < -20);
    CHECK(high > 20);
    CHECK(high < 90);
    CHECK(blackRows(lastPanorama(dir / "full")) > 0);
    CHECK(blackRows(lastPanorama(dir / "band")) == 0);
    CHECK(uncoveredOf(band) * 10 < uncoveredOf(full));
    // The band is part of the cache key: a second run loads the band's LUT, not the sphere's.
    const auto again = run(common + " --lat-range auto --output png:" + (dir / "again").string());
    INFO(again.out);
    REQUIRE(again.code == 0);
    CHECK(again.out.find("-lat") != std::string::npos);
    CHECK(uncoveredOf(again) == uncoveredOf(band));
    // The same band given by hand (and through the config file) is the same panorama.
    std::ofstream(dir / "band.json") << R"({"lat-range": ")" << std::to_string(low) << "," << std::to_string(high)
                                     << R"("})";
    const auto manual = run(common + " --config " + (dir / "band.json").string() + " --output png:" +
                            (dir / "manual").string());
    INFO(manual.out);
    REQUIRE(manual.code == 0);
    CHECK(manual.out.find("stay black") == std::string::npos); // the band is inside what the cameras see
    CHECK(blackRows(lastPanorama(dir / "manual")) == 0);
}
