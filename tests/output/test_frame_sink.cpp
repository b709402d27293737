// The built-in file outputs of camheadd --output: the y4m header's frame rate is the exact
// fraction of the frame period, and PNG snapshots replace their file atomically.
#include "camhead/pipeline/frame_sink.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

using namespace camhead;
using namespace camhead::pipeline;

namespace {

std::filesystem::path scratch(const std::string& name)
{
    auto dir = std::filesystem::path(CAMHEAD_BINARY_DIR) / "tests" / "output" / "scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

image::Image8 pattern(int w, int h)
{
    image::Image8 img{w, h, 3, {}};
    img.samples.resize(std::size_t(w) * std::size_t(h) * 3);
    for (std::size_t i = 0; i < img.samples.size(); ++i)
        img.samples[i] = std::uint8_t(i * 7);
    return img;
}

std::string firstLine(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::string line;
    std::getline(in, line);
    return line;
}

std::string run(const std::string& command)
{
    std::string out;
    FILE* pipe = popen(command.c_str(), "r");
    REQUIRE(pipe);
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe))
        out += buf;
    pclose(pipe);
    return out;
}

} // namespace

TEST_CASE("y4m header: the frame rate is the exact fraction, not a millihertz rounding")
{
    const auto dir = scratch("y4m-rate");
    struct Case {
        double fps;
        const char* rate;
    };
    // camheadd opens its sinks with 1e9 / the frame-sync period in ns. emu-ring8's period
    // is 3333688 ticks of 100 MHz (the sensor's 33326885 ns + 1000 ticks of margin):
    // 33336880 ns, 29.9968 fps, which the summary prints as 30.00 and the old header as
    // F29997:1000.
    const Case cases[] = {
        {1e9 / 33336880.0, "F12500000:416711"},
        {1e9 / 33333333.0, "F1000000000:33333333"},
        {30.0, "F30:1"},
        {29.97, "F2997:100"},
        {30000.0 / 1001.0, "F30000:1001"},
        {60.0, "F60:1"},
    };
    for (const auto& c : cases) {
        INFO(c.rate);
        const auto file = dir / "a.y4m";
        auto sink = makeSink("y4m:" + file.string(), {});
        REQUIRE(sink);
        REQUIRE((*sink)->open(16, 8, c.fps));
        REQUIRE((*sink)->write(pattern(16, 8), 1));
        REQUIRE((*sink)->close());
        CHECK(firstLine(file) ==
              std::string("YUV4MPEG2 W16 H8 ") + c.rate + " Ip A1:1 C420jpeg XYSCSS=420JPEG XCOLORRANGE=FULL");
    }
    // ffmpeg reads the exact rate back.
    const auto file = dir / "exact.y4m";
    auto sink = makeSink("y4m:" + file.string(), {});
    REQUIRE(sink);
    REQUIRE((*sink)->open(16, 8, 1e9 / 33336880.0));
    REQUIRE((*sink)->write(pattern(16, 8), 1));
    REQUIRE((*sink)->close());
    const auto probe = run("ffprobe -v error -show_entries stream=r_frame_rate -of default=noprint_wrappers=1 '" +
                           file.string() + "' 2>&1");
    CHECK(probe == "r_frame_rate=12500000/416711\n");
}

TEST_CASE("y4m: a frame that does not reach the file fails its own write, not the close")
{
    // /dev/full takes nothing (ENOSPC). A 16x8 frame (198 bytes) fits stdio's buffer: before
    // each frame was flushed, write() succeeded and the frame was counted as written.
    if (!std::filesystem::exists("/dev/full"))
        return;
    auto sink = makeSink("y4m:/dev/full", {});
    REQUIRE(sink);
    auto opened = (*sink)->open(16, 8, 30.0);
    REQUIRE_FALSE(opened);
    CHECK(opened.error().message().find("y4m:/dev/full: writing /dev/full: No space left on device") == 0);
    auto written = (*sink)->write(pattern(16, 8), 1);
    REQUIRE_FALSE(written);
    CHECK(written.error().message().find("y4m:/dev/full: writing /dev/full") != std::string::npos);
}

TEST_CASE("png snapshots go through a unique temporary: a stale or foreign FILE.tmp does not stop them")
{
    const auto dir = scratch("png-atomic");
    // The old writer always used panorama-0001.png.tmp; something in its way made every snapshot fail.
    std::filesystem::create_directories(dir / "panorama-0001.png.tmp");
    std::vector<std::string> notes;
    SinkOptions options;
    options.snapshotEvery = 1;
    options.note = [&notes](const std::string& text) { notes.push_back(text); };
    auto sink = makeSink("png:" + dir.string(), options);
    REQUIRE(sink);
    REQUIRE((*sink)->open(16, 8, 30));
    const auto img = pattern(16, 8);
    auto written = (*sink)->write(img, 1);
    INFO((written ? std::string() : written.error().message()));
    REQUIRE(written);
    REQUIRE((*sink)->write(img, 2)); // and again over an existing file
    REQUIRE((*sink)->close());
    auto back = image::readPng8(dir / "panorama-0001.png");
    REQUIRE(back);
    CHECK(back->samples == img.samples);
    CHECK(notes.size() == 2);
    // Nothing else is left behind (no temporaries).
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
        names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    CHECK(names == std::vector<std::string>{"panorama-0001.png", "panorama-0001.png.tmp", "panorama-0002.png"});
    // A file that cannot be written is named once in the error.
    auto bad = savePng(dir / "no-such-dir" / "x.png", img);
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message().find("no-such-dir/x.png") != std::string::npos);
}
