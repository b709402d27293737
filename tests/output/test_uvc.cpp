// UVC gadget: configfs tree in a temp dir, tear-down, bandwidth refusal/downsizing, YUYV and MJPEG payloads.
#include "camhead/output/uvc.hpp"
#include "temp_dir.hpp"

#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <memory>

using namespace camhead;
using namespace camhead::output;
namespace fs = std::filesystem;

namespace {

UvcGadgetConfig gadget()
{
    UvcGadgetConfig config;
    config.formats = {
        {UvcFormat::yuyv, {{640, 360, {333333, 666666}}, {1280, 720, {333333, 666666, 1000000}}}},
        {UvcFormat::mjpeg, {{1280, 720, {333333}}, {1920, 1080, {333333, 666666}}}}};
    config.udc = "fe800000.usb";
    return config;
}

std::string slurp(const fs::path& path)
{
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    while (!text.empty() && text.back() == '\n')
        text.pop_back();
    return text;
}

image::Image8 gradient(int width, int height)
{
    image::Image8 img{width, height, 3, std::vector<std::uint8_t>(std::size_t(width) * height * 3)};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            auto* p = &img.samples[(std::size_t(y) * width + x) * 3];
            p[0] = std::uint8_t(x * 255 / width);
            p[1] = std::uint8_t(y * 255 / height);
            p[2] = 128;
        }
    return img;
}

} // namespace

TEST_CASE("the configfs tree follows the kernel's gadget_uvc layout", "[uvc]")
{
    test::TempDir dir;
    const fs::path root = dir.path();
    REQUIRE(setupUvcGadget(root, gadget()));
    const fs::path g = root / "usb_gadget" / "camhead";
    const fs::path f = g / "functions" / "uvc.0";
    CHECK(slurp(g / "idVendor") == "0x1d6b");
    CHECK(slurp(g / "idProduct") == "0x0104");
    CHECK(slurp(g / "strings/0x409/product") == "camhead panorama");
    CHECK(slurp(g / "configs/c.1/strings/0x409/configuration") == "UVC");
    CHECK(fs::is_symlink(f / "control/class/fs/h"));
    CHECK(fs::is_symlink(f / "control/class/ss/h"));
    CHECK(slurp(f / "streaming/uncompressed/u/720p/wWidth") == "1280");
    CHECK(slurp(f / "streaming/uncompressed/u/720p/dwFrameInterval") == "333333\n666666\n1000000");
    CHECK(slurp(f / "streaming/uncompressed/u/720p/dwDefaultFrameInterval") == "333333");
    CHECK(slurp(f / "streaming/uncompressed/u/720p/dwMaxVideoFrameBufferSize") == "1843200");
    CHECK(slurp(f / "streaming/mjpeg/m/1080p/wHeight") == "1080");
    CHECK(fs::is_symlink(f / "streaming/header/h/u"));
    CHECK(fs::is_symlink(f / "streaming/header/h/m"));
    for (const char* cls : {"fs", "hs", "ss"})
        CHECK(fs::is_symlink(f / "streaming/class" / cls / "h"));
    CHECK(slurp(f / "streaming_maxpacket") == "3072");
    CHECK(fs::is_symlink(g / "configs/c.1/uvc.0"));
    CHECK(fs::read_symlink(g / "configs/c.1/uvc.0") == f);
    CHECK(slurp(g / "UDC") == "fe800000.usb");
}

TEST_CASE("tear-down unbinds and removes the whole gadget", "[uvc]")
{
    test::TempDir dir;
    const fs::path root = dir.path();
    REQUIRE(setupUvcGadget(root, gadget()));
    REQUIRE(teardownUvcGadget(root, "camhead", true));
    CHECK_FALSE(fs::exists(root / "usb_gadget" / "camhead"));
    CHECK(fs::exists(root / "usb_gadget"));
    CHECK(teardownUvcGadget(root, "camhead", true).error().code() == Errc::not_found);
}

TEST_CASE("a configfs path that cannot be made is named", "[uvc]")
{
    test::TempDir dir;
    const fs::path root = dir.path();
    { std::ofstream blocker(root / "usb_gadget"); } // a file where the directory should be
    auto status = setupUvcGadget(root, gadget());
    REQUIRE_FALSE(status);
    CHECK(status.error().message().find("usb_gadget") != std::string::npos);
}

TEST_CASE("high-speed USB refuses 1080p30 YUYV and downsizes to 720p10", "[uvc]")
{
    const auto config = gadget();
    CHECK(uvcLinkBytesPerSecond(config) == 24'576'000u);
    auto refused = checkUvcBandwidth(config, UvcFormat::yuyv, 1920, 1080, 333333, false);
    REQUIRE_FALSE(refused);
    CHECK(refused.error().code() == Errc::refused);
    CHECK(refused.error().message().find("YUYV 1920x1080 at 30.00 fps needs 124416 kB/s") !=
          std::string::npos);
    auto down = checkUvcBandwidth(config, UvcFormat::yuyv, 1920, 1080, 333333, true);
    REQUIRE(down);
    CHECK(down->width == 1280);
    CHECK(down->height == 720);
    CHECK(down->interval == 1000000); // 10 fps: 18.4 MB/s fits, 15 fps (27.6 MB/s) does not
    CHECK(down->note.find("streaming YUYV 1280x720 at 10.00 fps instead") != std::string::npos);
    // MJPEG counts its declared worst-case buffer (a quarter of YUYV): 1080p15 fits, 1080p30 not.
    auto mjpeg = checkUvcBandwidth(config, UvcFormat::mjpeg, 1920, 1080, 666666, false);
    REQUIRE(mjpeg);
    CHECK(mjpeg->note.empty());
    auto mjpeg30 = checkUvcBandwidth(config, UvcFormat::mjpeg, 1920, 1080, 333333, true);
    REQUIRE(mjpeg30);
    CHECK(mjpeg30->interval == 666666);
    auto superSpeed = config;
    superSpeed.speed = UsbSpeed::super;
    superSpeed.maxBurst = 15;
    CHECK(checkUvcBandwidth(superSpeed, UvcFormat::yuyv, 1920, 1080, 333333, false));
}

TEST_CASE("YUYV packs BT.601 limited range pairs", "[uvc]")
{
    image::Image8 img{2, 1, 3, {255, 255, 255, 0, 0, 0}};
    auto yuyv = packYuyv(img);
    REQUIRE(yuyv);
    REQUIRE(yuyv->size() == 4);
    CHECK((*yuyv)[0] == 235);
    CHECK((*yuyv)[2] == 16);
    CHECK((*yuyv)[1] == 128);
    CHECK((*yuyv)[3] == 128);
    CHECK(packYuyv({3, 1, 3, std::vector<std::uint8_t>(9)}).error().message().find("odd") !=
          std::string::npos);
}

TEST_CASE("MJPEG frames are JPEGs ffprobe decodes at the right size", "[uvc]")
{
    auto jpeg = encodeMjpeg(gradient(640, 360));
    REQUIRE(jpeg);
    REQUIRE(jpeg->size() > 4);
    CHECK((*jpeg)[0] == 0xff);
    CHECK((*jpeg)[1] == 0xd8);
    CHECK((*jpeg)[jpeg->size() - 2] == 0xff);
    CHECK((*jpeg)[jpeg->size() - 1] == 0xd9);
    CHECK(jpeg->size() < uvcFrameBytes(UvcFormat::mjpeg, 640, 360));
    if (std::system("ffprobe -version >/dev/null 2>&1") != 0) {
        WARN("ffprobe not installed: checked the JPEG markers only");
        return;
    }
    test::TempDir dir;
    const auto file = fs::path(dir.path()) / "frame.jpg";
    {
        std::ofstream out(file, std::ios::binary);
        out.write(reinterpret_cast<const char*>(jpeg->data()), std::streamsize(jpeg->size()));
    }
    const std::string command = "ffprobe -v error -select_streams v:0 -show_entries "
                                "stream=codec_name,width,height -of csv=p=0 '" +
                                file.string() + "'";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
    REQUIRE(pipe);
    char line[128] = {};
    REQUIRE(std::fgets(line, sizeof line, pipe.get()));
    CHECK(std::string(line) == "mjpeg,640,360\n");
}
