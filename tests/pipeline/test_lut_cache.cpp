// The LUT cache's bound: every view pose and blend adds a file, the oldest go beyond
// kMaxCachedLuts; files the cache did not name and the one just written stay.
#include "camhead/pipeline/lut_manager.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

using namespace camhead::pipeline;
namespace fs = std::filesystem;

TEST_CASE("the LUT cache keeps its newest files and nothing it did not name", "[lut-cache]")
{
    const auto dir = fs::path(CAMHEAD_BINARY_DIR) / "tests" / "pipeline" / "scratch" / "lut-cache";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const auto now = fs::file_time_type::clock::now();
    const auto make = [&](const std::string& name, int ageSeconds) {
        std::ofstream(dir / name) << "x";
        fs::last_write_time(dir / name, now - std::chrono::seconds(ageSeconds));
    };
    const std::size_t total = kMaxCachedLuts + 4;
    for (std::size_t i = 0; i < total; ++i) {
        char name[96];
        std::snprintf(name, sizeof name, "%016zx-rect-y%zu-gaussian-k2-of4-b2.lut", i, i);
        make(name, int(1000 - i)); // file 0 the oldest
        make(std::string(name) + ".stats", int(1000 - i));
    }
    make("notes.lut", 5000);                // not a cache name: kept however old
    make("0123456789abcdefXrect.lut", 5000); // no '-' after the hash: kept
    const auto keep = dir / "0000000000000000-rect-y0-gaussian-k2-of4-b2.lut"; // the oldest, just written
    pruneLutCache(dir, keep);
    std::size_t luts = 0;
    for (const auto& e : fs::directory_iterator(dir))
        luts += e.path().extension() == ".lut";
    CHECK(luts == kMaxCachedLuts + 2); // the cache's newest (with `keep`) and the two foreign ones
    CHECK(fs::exists(keep));
    CHECK(fs::exists(dir / "notes.lut"));
    CHECK(fs::exists(dir / "0123456789abcdefXrect.lut"));
    // Files 1..4, the oldest but `keep`, are gone with their .stats; 5 stays.
    for (int i = 1; i <= 4; ++i) {
        char name[96];
        std::snprintf(name, sizeof name, "%016x-rect-y%d-gaussian-k2-of4-b2.lut", i, i);
        CHECK_FALSE(fs::exists(dir / name));
        CHECK_FALSE(fs::exists(dir / (std::string(name) + ".stats")));
    }
    CHECK(fs::exists(dir / "0000000000000005-rect-y5-gaussian-k2-of4-b2.lut"));
    // Within the bound nothing goes; an absent directory is no error.
    pruneLutCache(dir, keep);
    std::size_t again = 0;
    for (const auto& e : fs::directory_iterator(dir))
        again += e.path().extension() == ".lut";
    CHECK(again == luts);
    pruneLutCache(dir / "absent", keep);
}
