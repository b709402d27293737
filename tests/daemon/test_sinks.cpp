// Frame sinks (PNG, YUV4MPEG2 checked with ffprobe) and the exposure-mode registry.
#include "camhead/pipeline/exposure.hpp"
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
    auto dir = std::filesystem::path(CAMHEAD_BINARY_DIR) / "tests" / "daemon" / "scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

image::Image8 gradient(int w, int h)
{
    image::Image8 img{w, h, 3, {}};
    img.samples.resize(std::size_t(w) * std::size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            auto* p = &img.samples[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3];
            p[0] = std::uint8_t(x * 255 / (w - 1));
            p[1] = std::uint8_t(y * 255 / (h - 1));
            p[2] = 200;
        }
    return img;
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

TEST_CASE("BT.601 full-range conversion of primaries")
{
    auto white = rgbToYcbcr601Full(255, 255, 255);
    CHECK(int(white.y) == 255);
    CHECK(int(white.cb) == 128);
    CHECK(int(white.cr) == 128);
    auto black = rgbToYcbcr601Full(0, 0, 0);
    CHECK(int(black.y) == 0);
    auto red = rgbToYcbcr601Full(255, 0, 0);
    CHECK(int(red.y) == 76);
    CHECK(int(red.cb) == 85);
    CHECK(int(red.cr) == 255);
    auto blue = rgbToYcbcr601Full(0, 0, 255);
    CHECK(int(blue.y) == 29);
    CHECK(int(blue.cb) == 255);
}

TEST_CASE("sink specs: unknown kinds and empty arguments are errors naming the spec")
{
    auto bad = makeSink("mp4:x", {});
    REQUIRE(!bad);
    CHECK(bad.error().message().find("mp4:x") != std::string::npos);
    CHECK(bad.error().message().find("png") != std::string::npos);
    CHECK(!makeSink("png:", {}));
    CHECK(!makeSink("out", {}));
    // A kind alone only where its usage line marks the argument optional.
    auto bare = makeSink("png", {});
    REQUIRE(!bare);
    CHECK(bare.error().message() == "output 'png': needs an argument (written png:ARGUMENT)");
    REQUIRE(registerSink("test-opt", "test-opt[:X]  optional argument",
                         [](const std::string& argument, const SinkOptions&) -> Result<std::unique_ptr<FrameSink>> {
                             return fail(Errc::unsupported, "argument '" + argument + "'");
                         }));
    auto optional = makeSink("test-opt", {});
    REQUIRE(!optional);
    CHECK(optional.error().message() == "argument ''");
    CHECK(!registerSink("png", "dup", nullptr));
    REQUIRE(registerSink("test-null", "test-null:X  nothing", [](const std::string&, const SinkOptions&)
                             -> Result<std::unique_ptr<FrameSink>> { return fail(Errc::unsupported, "test kind"); }));
    auto made = makeSink("test-null:x", {});
    REQUIRE(!made);
    CHECK(made.error().message() == "test kind");
    CHECK(sinkUsage().size() >= 4);
}

TEST_CASE("png sink writes every Nth frame and the last one")
{
    const auto dir = scratch("png");
    std::vector<std::string> notes;
    SinkOptions options;
    options.snapshotEvery = 2;
    options.note = [&](const std::string& n) { notes.push_back(n); };
    auto sink = makeSink("png:" + dir.string(), options);
    REQUIRE(sink);
    REQUIRE((*sink)->open(32, 16, 30));
    const auto img = gradient(32, 16);
    for (std::uint64_t i = 1; i <= 5; ++i)
        REQUIRE((*sink)->write(img, i));
    REQUIRE((*sink)->close());
    CHECK(std::filesystem::exists(dir / "panorama-0002.png"));
    CHECK(std::filesystem::exists(dir / "panorama-0004.png"));
    CHECK(std::filesystem::exists(dir / "panorama-0005.png"));
    CHECK(!std::filesystem::exists(dir / "panorama-0003.png"));
    CHECK(notes.size() == 3);
    auto back = image::readPng8(dir / "panorama-0005.png");
    REQUIRE(back);
    CHECK(back->samples == img.samples);
}

TEST_CASE("y4m sinks: header, plane sizes, and ffprobe reads them")
{
    const auto dir = scratch("y4m");
    for (const bool c444 : {false, true}) {
        const auto path = dir / (c444 ? "a444.y4m" : "a420.y4m");
        auto sink = makeSink(std::string(c444 ? "y4m444:" : "y4m:") + path.string(), {});
        REQUIRE(sink);
        REQUIRE((*sink)->open(33, 17, 29.97));
        const auto img = gradient(33, 17);
        for (std::uint64_t i = 1; i <= 3; ++i)
            REQUIRE((*sink)->write(img, i));
        CHECK(!(*sink)->write(gradient(32, 16), 4)); // wrong size refused
        REQUIRE((*sink)->close());
        std::ifstream in(path, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), {});
        const auto eol = bytes.find('\n');
        const std::string header = bytes.substr(0, eol);
        CHECK(header == std::string("YUV4MPEG2 W33 H17 F2997:100 Ip A1:1 ") +
                            (c444 ? "C444 XYSCSS=444" : "C420jpeg XYSCSS=420JPEG") + " XCOLORRANGE=FULL");
        const std::size_t frameBytes = c444 ? 33 * 17 * 3 : 33 * 17 + 2 * 17 * 9;
        CHECK(bytes.size() == eol + 1 + 3 * (6 + frameBytes));
        // First luma sample: RGB (0, 0, 200).
        CHECK(std::uint8_t(bytes[eol + 1 + 6]) == rgbToYcbcr601Full(0, 0, 200).y);

        const std::string probe = run("ffprobe -v error -count_frames -show_entries "
                                      "stream=width,height,pix_fmt,color_range,nb_read_frames -of "
                                      "default=noprint_wrappers=1 '" +
                                      path.string() + "' 2>&1");
        INFO(probe);
        CHECK(probe.find("width=33") != std::string::npos);
        CHECK(probe.find("height=17") != std::string::npos);
        CHECK(probe.find(c444 ? "pix_fmt=yuv444p" : "pix_fmt=yuv420p") != std::string::npos);
        CHECK(probe.find("color_range=pc") != std::string::npos);
        CHECK(probe.find("nb_read_frames=3") != std::string::npos);
    }
    auto unwritable = makeSink("y4m:/nonexistent-dir/x.y4m", {});
    REQUIRE(unwritable);
    auto opened = (*unwritable)->open(16, 16, 30);
    REQUIRE(!opened);
    CHECK(opened.error().message().find("/nonexistent-dir/x.y4m") != std::string::npos);
}

TEST_CASE("exposure modes: fixed:US, errors, registration")
{
    auto fixed = makeExposureController("fixed:2500");
    REQUIRE(fixed);
    CHECK((*fixed)->spec() == "fixed:2500");
    std::vector<CameraFrameStats> cams(3);
    const auto req = (*fixed)->update(1, cams);
    REQUIRE(req.size() == 3);
    CHECK(req[2].exposureUs == 2500);
    CHECK(req[2].gain == 1);
    for (const char* bad : {"fixed:", "fixed:abc", "fixed:0", "fixed:-5", "auto", ""}) {
        INFO(bad);
        auto c = makeExposureController(bad);
        REQUIRE(!c);
        CHECK(c.error().message().find(std::string(bad)) != std::string::npos);
    }
    CHECK(!registerExposureMode("fixed", "dup", nullptr));
    REQUIRE(registerExposureMode("test-half", "test-half  half", [](const std::string&)
                                     -> Result<std::unique_ptr<ExposureController>> {
                                         return std::make_unique<FixedExposure>(500, 2);
                                     }));
    auto half = makeExposureController("test-half");
    REQUIRE(half);
    CHECK((*half)->update(1, cams)[0].gain == 2);
}

TEST_CASE("png and y4m sinks write each view next to the panorama, named by the view", "[view]")
{
    const auto dir = scratch("views");
    SinkOptions options;
    options.snapshotEvery = 2;
    auto png = makeSink("png:" + (dir / "png").string(), options);
    auto y4m = makeSink("y4m:" + (dir / "out.y4m").string(), options);
    REQUIRE((png && y4m));
    REQUIRE((*png)->open(32, 16, 30));
    REQUIRE((*y4m)->open(32, 16, 30));
    const auto pano = gradient(32, 16);
    const std::vector<ViewFrame> views{{"front", gradient(20, 12)}, {"up", gradient(16, 16)}};
    for (std::uint64_t i = 1; i <= 3; ++i)
        for (auto* sink : {&*png, &*y4m}) {
            REQUIRE((*sink)->write(pano, i));
            REQUIRE((*sink)->writeViews(views, i));
        }
    REQUIRE((*png)->close());
    REQUIRE((*y4m)->close());
    // png: at the panorama's cadence (every 2nd, and the last).
    for (const char* name : {"view-front-0002.png", "view-up-0002.png", "view-front-0003.png", "view-up-0003.png"})
        CHECK(std::filesystem::exists(dir / "png" / name));
    CHECK(!std::filesystem::exists(dir / "png" / "view-front-0001.png"));
    auto back = image::readPng8(dir / "png" / "view-front-0003.png");
    REQUIRE(back);
    CHECK(back->samples == views[0].frame.samples);
    // y4m: a stream per view of its own size, every frame (4:2:0: w*h + 2 * ceil(w/2) * ceil(h/2)).
    std::ifstream front(dir / "out-front.y4m", std::ios::binary);
    std::string header;
    REQUIRE(std::getline(front, header));
    CHECK(header.rfind("YUV4MPEG2 W20 H12 ", 0) == 0);
    CHECK(std::filesystem::file_size(dir / "out-front.y4m") == header.size() + 1 + 3 * (6 + 20 * 12 + 2 * 10 * 6));
    CHECK(std::filesystem::file_size(dir / "out-up.y4m") > 3 * (6 + 16 * 16));
}
