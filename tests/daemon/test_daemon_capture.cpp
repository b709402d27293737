// camheadd on a board whose slots 2 and 5 are kernel-driven (V4L2, emulated
// video node + sensor sub-device) against the all-PL emu-ring8 (issue 10).
// Small rig (quarter resolution), small panorama, few frames: seconds per run.
#include "small_ring.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using Json = nlohmann::json;
namespace fs = std::filesystem;
using namespace camhead::test;

namespace {

const fs::path sourceDir = CAMHEAD_SOURCE_DIR;
const std::string scene = (fs::path(CAMHEAD_DATA_DIR) / "hdr" / "courtyard.exr").string();

std::string common(const fs::path& dir, int frames)
{
    return " --bsp-dir " + (sourceDir / "bsp").string() + " --scene " + scene + " --size 128x64 --frames " +
           std::to_string(frames) + " --ae fixed:10000 --lut-cache " + (dir / "lut-cache").string();
}

std::vector<unsigned char> bytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    REQUIRE(in);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::size_t count(const std::string& text, const std::string& what)
{
    std::size_t n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

} // namespace

TEST_CASE("camheadd: kernel-driven slots stream into the panorama like PL-received ones")
{
    const auto dir = scratch("capture-v4l2");
    const auto v4l2 = smallBoard(dir, "emu-ring8-v4l2");
    const auto fpga = smallBoard(dir, "emu-ring8");
    auto a = run("--board " + v4l2.string() + common(dir, 5) + " --stats-json " + (dir / "v4l2.json").string() +
                 " --output y4m444:" + (dir / "v4l2.y4m").string());
    INFO(a.out);
    REQUIRE(a.code == 0);
    auto b = run("--board " + fpga.string() + common(dir, 5) + " --stats-json " + (dir / "fpga.json").string() +
                 " --output y4m444:" + (dir / "fpga.y4m").string());
    INFO(b.out);
    REQUIRE(b.code == 0);
    // Bring-up opens the kernel slots instead of probing them over I2C.
    CHECK(a.out.find("slot 2 imx219   v4l2 /dev/video2 + /dev/v4l-subdev2 up (kernel driver)") != std::string::npos);
    CHECK(a.out.find("slot 5 imx219   v4l2 /dev/video5 + /dev/v4l-subdev5 up (kernel driver)") != std::string::npos);
    CHECK(a.out.find("cam-mux.ch2") == std::string::npos);
    CHECK(a.out.find("8 of 8 sensors up") != std::string::npos);
    const Json sa = readJson(dir / "v4l2.json"), sb = readJson(dir / "fpga.json");
    CHECK(sa["frames"] == 5);
    for (const auto& camera : sa["cameras"]) {
        INFO(camera.dump());
        CHECK(camera["state"] == "up");
        CHECK(camera["frames"] == 5);
        CHECK(camera["errors"] == 0);
        // 10000 us is 529 lines of 3448 pixels at 182.4 MHz on both paths.
        CHECK(camera["exposure_us"].get<double>() == Approx(529 * 3448 / 182.4).epsilon(1e-9));
    }
    CHECK(sa["health"].empty());
    CHECK(sa["coverage"].get<double>() == sb["coverage"].get<double>());
    // Pixel agreement. The emulated kernel camera renders with the PL sensor's
    // renderer, optics, noise seed and frame numbering, at the same exposure
    // in lines. The import demosaics with the receiver's arithmetic. So the
    // panoramas must be identical, noise included: the bound is 0 codes, and
    // any difference is a bug in the import, the exposure or the attribution.
    const auto pa = bytes(dir / "v4l2.y4m"), pb = bytes(dir / "fpga.y4m");
    REQUIRE(pa.size() == pb.size());
    REQUIRE(pa.size() > 5 * 128 * 64 * 3);
    std::size_t differing = 0;
    int worst = 0;
    for (std::size_t i = 0; i < pa.size(); ++i)
        if (pa[i] != pb[i]) {
            ++differing;
            worst = std::max(worst, std::abs(int(pa[i]) - int(pb[i])));
        }
    std::printf("emu-ring8-v4l2 vs emu-ring8, 128x64, 5 frames: %zu of %zu bytes differ (max %d); coverage %.4f\n",
                differing, pa.size(), worst, sa["coverage"].get<double>());
    CHECK(differing == 0);
    // The panorama is not black: the kernel slots' part of it carries the scene.
    CHECK(std::count_if(pa.begin(), pa.end(), [](unsigned char v) { return v > 40; }) > 1000);
}

TEST_CASE("camheadd: a kernel camera unplugged mid-stream is dropped once and streaming goes on")
{
    const auto dir = scratch("capture-unplug");
    const auto v4l2 = smallBoard(dir, "emu-ring8-v4l2");
    const auto fpga = smallBoard(dir, "emu-ring8");
    auto a = run("--board " + v4l2.string() + common(dir, 6) + " --inject sensor-die:2@3 --stats-json " +
                 (dir / "v4l2.json").string());
    INFO(a.out);
    CHECK(a.code == 3); // degraded: streamed with the rest
    auto b = run("--board " + fpga.string() + common(dir, 6) + " --inject sensor-die:2@3 --stats-json " +
                 (dir / "fpga.json").string());
    INFO(b.out);
    CHECK(b.code == 3);
    CHECK(count(a.out, "camera 2 failed after frame 2: /dev/video2: VIDIOC_DQBUF: No such device; dropped from the panorama") == 1);
    CHECK(count(a.out, "LUT rebuilt without camera 2") == 1);
    const Json sa = readJson(dir / "v4l2.json"), sb = readJson(dir / "fpga.json");
    CHECK(sa["frames"] == 6);
    CHECK(sa["failed_cameras"] == Json::array({2}));
    CHECK(sa["cameras"][2]["state"] == "failed");
    CHECK(sa["cameras"][2]["frames"] == 2);
    CHECK(sa["cameras"][5]["frames"] == 6);
    CHECK(sa["health"]["sensor_failures"] == 1);
    CHECK(sa["health"]["lut_rebuilds"] == 1);
    // The same LUT rebuild as a PL camera dying at the same frame.
    CHECK(sa["coverage"].get<double>() == sb["coverage"].get<double>());
}

TEST_CASE("camheadd: a kernel camera's missed frame is a frame timeout; its previous frame is stitched again")
{
    const auto dir = scratch("capture-timeout");
    const auto v4l2 = smallBoard(dir, "emu-ring8-v4l2");
    auto r = run("--board " + v4l2.string() + common(dir, 5) + " --inject frame-timeout:5@2 --stats-json " +
                 (dir / "s.json").string());
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(count(r.out, "camera 5: v4l2 /dev/video5 + /dev/v4l-subdev5 delivered no frame at frame 2; stitching its previous frame") == 1);
    const Json s = readJson(dir / "s.json");
    CHECK(s["health"]["frame_timeouts"] == 1);
    CHECK(s["failed_cameras"].empty());
    CHECK(s["cameras"][5]["frames"] == 4);
    CHECK(s["cameras"][5]["errors"] == 1);
}

TEST_CASE("camheadd: bad capture configuration names the slot and the field")
{
    const auto dir = scratch("capture-bad");
    auto edited = [&](const std::string& tag, const std::function<void(Json&)>& edit) {
        const auto sub = dir / tag;
        fs::create_directories(sub);
        return smallBoard(sub, "emu-ring8-v4l2", edit);
    };
    struct Case {
        std::string tag;
        std::function<void(Json&)> edit;
        std::string expected;
    };
    for (const auto& c : std::vector<Case>{
             {"no-video", [](Json& b) { b["sensors"][2]["capture"].erase("video"); }, "$.sensors[2].capture"},
             {"backend", [](Json& b) { b["sensors"][5]["capture"]["backend"] = "gstreamer"; },
              "$.sensors[5].capture.backend: unknown capture backend \"gstreamer\" (known: fpga, libcamera, v4l2)"},
             {"controls", [](Json& b) { b["sensors"][2]["capture"]["controls"] = "imx999"; }, "camera slot 2"}}) {
        INFO(c.tag);
        auto r = run("--board " + edited(c.tag, c.edit).string() + common(dir, 0));
        INFO(r.out);
        CHECK(r.code != 0);
        CHECK(r.out.find(c.expected) != std::string::npos);
    }
    // A slot whose driver did not bind (no video node) is down at bring-up
    // with the Source's error; the head streams with the others.
    const auto board = smallBoard(dir, "emu-ring8-v4l2");
    auto r = run("--board " + board.string() + common(dir, 3) + " --inject sensor-nack:2 --stats-json " +
                 (dir / "missing.json").string());
    INFO(r.out);
    CHECK(r.code == 3);
    CHECK(r.out.find("slot 2 imx219   v4l2 /dev/video2") != std::string::npos);
    CHECK(r.out.find("DOWN: not-found: camera slot 2: /dev/video2: No such file or directory") != std::string::npos);
    const Json s = readJson(dir / "missing.json");
    CHECK(s["frames"] == 3);
    CHECK(s["failed_cameras"] == Json::array({2}));
}
