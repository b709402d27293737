// Image files: the shared photo, an HDR map and a raw Bayer frame decode to linear light.
#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sys/stat.h>
#include <unistd.h>

using namespace camhead;

namespace {
const std::filesystem::path data = CAMHEAD_DATA_DIR;
}

TEST_CASE("the sRGB curve round-trips and has its linear toe", "[image]")
{
    CHECK(image::srgbToLinear(0.0f) == 0.0f);
    CHECK(image::srgbToLinear(1.0f) == Approx(1.0f));
    CHECK(image::srgbToLinear(0.04f) == Approx(0.04f / 12.92f));
    for (float v : {0.001f, 0.2f, 0.5f, 0.9f})
        CHECK(image::srgbToLinear(image::linearToSrgb(v)) == Approx(v).epsilon(1e-5));
}

TEST_CASE("the 360-degree JPEG decodes to 4096x2048 linear RGB", "[image]")
{
    auto photo = image::readLinear(data / "scenes" / "pannellum_examplepano.jpg");
    REQUIRE(photo);
    CHECK(photo->width == 4096);
    CHECK(photo->height == 2048);
    CHECK(photo->channels == 3);
    const auto [lo, hi] = std::minmax_element(photo->samples.begin(), photo->samples.end());
    CHECK(*lo >= 0.0f);
    CHECK(*hi <= 1.0f);
}

TEST_CASE("an OpenEXR environment map keeps radiance above 1.0", "[image]")
{
    auto map = image::readLinear(data / "hdr" / "studio.exr");
    REQUIRE(map);
    CHECK(map->width == 1024);
    CHECK(map->height == 512);
    CHECK(map->channels == 3);
    CHECK(*std::max_element(map->samples.begin(), map->samples.end()) > 1.0f);
}

TEST_CASE("a 16-bit raw PNG is read as plain code values", "[image]")
{
    auto raw = image::readPng16(data / "raw" / "halide_bayer_small.png");
    REQUIRE(raw);
    CHECK(raw->channels == 1);
    CHECK(raw->width == 256);
    CHECK(raw->height == 344);
    // The file's largest code (decoded independently with zlib) is 1053: any
    // gamma conversion by the decoder would have moved it.
    CHECK(*std::max_element(raw->samples.begin(), raw->samples.end()) == 1053);
}

TEST_CASE("a file that is no image is refused by its content, not its name", "[image]")
{
    const auto path = std::filesystem::temp_directory_path() / "camhead-not-an-image.png";
    std::ofstream(path) << "hello";
    auto result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::parse);
    CHECK(result.error().message() == path.string() + ": not a PNG, JPEG or OpenEXR file");
    std::filesystem::remove(path);
    CHECK(image::readLinear(path).error().code() == Errc::not_found);
}

TEST_CASE("a written PNG reads back identically and leaves no temporary", "[image]")
{
    image::Image8 picture{3, 2, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18}};
    const auto path = std::filesystem::temp_directory_path() / "camhead-roundtrip.png";
    REQUIRE(image::writePng(path, picture));
    CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
    auto back = image::readPng8(path);
    REQUIRE(back);
    CHECK(back->samples == picture.samples);
    std::filesystem::remove(path);
}

namespace {

std::uint32_t crc32(const std::string& bytes)
{
    std::uint32_t crc = 0xffffffffu;
    for (unsigned char byte : bytes) {
        crc ^= byte;
        for (int bit = 0; bit < 8; ++bit)
            crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

std::string bigEndian32(std::uint32_t value)
{
    return {static_cast<char>(value >> 24), static_cast<char>(value >> 16),
            static_cast<char>(value >> 8), static_cast<char>(value)};
}

std::string pngChunk(const std::string& type, const std::string& body)
{
    return bigEndian32(static_cast<std::uint32_t>(body.size())) + type + body +
           bigEndian32(crc32(type + body));
}

// A tiny PNG whose IHDR claims width x height 8-bit RGB pixels (CRCs correct).
std::filesystem::path craftedPng(const char* name, std::uint32_t width, std::uint32_t height)
{
    const std::string ihdr = bigEndian32(width) + bigEndian32(height) + std::string("\x08\x02\x00\x00\x00", 5);
    const std::string file = std::string("\x89PNG\r\n\x1a\n", 8) + pngChunk("IHDR", ihdr) +
                             pngChunk("IDAT", "") +
                             pngChunk("IEND", "");
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path, std::ios::binary) << file;
    return path;
}

std::string readAll(const std::filesystem::path& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::filesystem::path writeTemp(const char* name, const std::string& bytes)
{
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

} // namespace

TEST_CASE("a PNG header claiming 60000x60000 pixels is refused before any allocation", "[image]")
{
    const auto path = craftedPng("camhead-huge.png", 60000, 60000);
    CHECK(std::filesystem::file_size(path) == 57);
    const std::string expected =
        path.string() + ": 60000x60000 pixels is outside the decodable 1x1 to 16384x16384";
    auto linear = image::readLinear(path);
    REQUIRE_FALSE(linear);
    CHECK(linear.error().code() == Errc::refused);
    CHECK(linear.error().message() == expected);
    auto encoded = image::readPng8(path);
    REQUIRE_FALSE(encoded);
    CHECK(encoded.error().message() == expected);
    auto raw = image::readPng16(path);
    REQUIRE_FALSE(raw);
    CHECK(raw.error().message() == expected);
    std::filesystem::remove(path);
}

TEST_CASE("an image within the side limit but over the byte budget is refused", "[image]")
{
    // 16384 x 16384 RGB: within the side limit, but 3 GiB as floats and 1.5 GiB as 16-bit samples.
    const auto path = craftedPng("camhead-budget.png", 16384, 16384);
    auto linear = image::readLinear(path);
    REQUIRE_FALSE(linear);
    CHECK(linear.error().code() == Errc::refused);
    CHECK(linear.error().message() == path.string() + ": 16384x16384 pixels would take 3072 MiB "
                                                      "decoded, more than the 1024 MiB maximum");
    auto raw = image::readPng16(path); // 2 bytes a sample
    REQUIRE_FALSE(raw);
    CHECK(raw.error().message() == path.string() + ": 16384x16384 pixels would take 1536 MiB "
                                                   "decoded, more than the 1024 MiB maximum");
    std::filesystem::remove(path);
}

TEST_CASE("a JPEG whose frame header is patched to 60000x60000 is refused", "[image]")
{
    std::string bytes = readAll(data / "scenes" / "pannellum_examplepano.jpg");
    // Walk the marker segments to the start of frame (SOF0..SOF2): FF Cn, length, precision, height, width.
    std::size_t at = 2;
    while (at + 4 < bytes.size()) {
        REQUIRE(static_cast<unsigned char>(bytes[at]) == 0xff);
        const auto marker = static_cast<unsigned char>(bytes[at + 1]);
        if (marker >= 0xc0 && marker <= 0xc2)
            break;
        at += 2 + std::size_t(static_cast<unsigned char>(bytes[at + 2]) << 8 |
                              static_cast<unsigned char>(bytes[at + 3]));
    }
    REQUIRE(at + 9 < bytes.size());
    bytes.replace(at + 5, 4, std::string("\xea\x60\xea\x60", 4));
    const auto path = writeTemp("camhead-huge.jpg", bytes);
    auto result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::refused);
    CHECK(result.error().message() == path.string() +
                                          ": 60000x60000 pixels is outside the decodable 1x1 to 16384x16384");
    std::filesystem::remove(path);
}

TEST_CASE("an OpenEXR data window patched to 60000 pixels wide is refused", "[image]")
{
    std::string bytes = readAll(data / "hdr" / "studio.exr");
    const std::string attribute("dataWindow\0box2i\0", 17);
    const auto at = bytes.find(attribute);
    REQUIRE(at != std::string::npos);
    // size (4 bytes), then xMin yMin xMax yMax, little-endian int32.
    bytes.replace(at + attribute.size() + 4 + 8, 4, std::string("\x5f\xea\x00\x00", 4)); // 59999
    const auto path = writeTemp("camhead-wide.exr", bytes);
    auto result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::refused);
    CHECK(result.error().message().find(path.string() + ": 60000x512 pixels is outside") == 0);
    // Far beyond: OpenEXR's own header check refuses it before sizing its tables.
    bytes.replace(bytes.find(attribute) + attribute.size() + 4 + 12, 4, std::string("\xff\xff\xff\x3f", 4));
    writeTemp("camhead-wide.exr", bytes);
    result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::parse);
    CHECK(result.error().message().find(path.string() + ": OpenEXR read failed (") == 0);
    std::filesystem::remove(path);
}

TEST_CASE("an OpenEXR attribute that declares more bytes than the file holds is refused", "[image]")
{
    // The fuzzers' reproducer: OpenEXR allocated a string attribute's declared 1.6 GB.
    const auto crash = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "tests/fuzz/crashes/exr-string-attribute-size.bin";
    auto result = image::readLinear(crash);
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("past the end of the") != std::string::npos);
    // The same in a real file: the size of its "channels" attribute patched to 2^30.
    std::string bytes = readAll(data / "hdr" / "studio.exr");
    const std::string attribute("channels\0chlist\0", 16);
    const auto at = bytes.find(attribute);
    REQUIRE(at != std::string::npos);
    bytes.replace(at + attribute.size(), 4, std::string("\x00\x00\x00\x40", 4));
    const auto path = writeTemp("camhead-attr.exr", bytes);
    result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find(path.string() + ": OpenEXR attribute channels declares 1073741824 bytes") == 0);
    // The untouched file still reads.
    CHECK(image::readLinear(data / "hdr" / "studio.exr"));
    std::filesystem::remove(path);
}

TEST_CASE("a FIFO given as an image is refused instead of blocking in open()", "[image]")
{
    const auto fifo = std::filesystem::temp_directory_path() /
                      ("camhead-image-fifo-" + std::to_string(::getpid()));
    std::filesystem::remove(fifo);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    const std::string expected = fifo.string() + ": a FIFO, not a regular file";
    auto linear = image::readLinear(fifo);
    REQUIRE_FALSE(linear);
    CHECK(linear.error().code() == Errc::invalid_argument);
    CHECK(linear.error().message() == expected);
    auto png8 = image::readPng8(fifo);
    REQUIRE_FALSE(png8);
    CHECK(png8.error().message() == expected);
    auto png16 = image::readPng16(fifo);
    REQUIRE_FALSE(png16);
    CHECK(png16.error().message() == expected);
    std::filesystem::remove(fifo);
    CHECK(image::readLinear("/dev/null").error().message() == "/dev/null: a device, not a regular file");
}

TEST_CASE("an OpenEXR attribute of a fixed-layout type must declare that layout's size", "[image]")
{
    // The fuzzers' reproducer: a box2i declared 144 bytes; OpenEXR read 16, the next attribute
    // out of step, and asked for 1.7 GB.
    const auto crash = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "tests/fuzz/crashes/exr-box2i-size.bin";
    auto result = image::readLinear(crash);
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("of type box2i declares 144 bytes, not 16") != std::string::npos);
}

TEST_CASE("an OpenEXR data window far from the origin is refused", "[image]")
{
    // The fuzzers' reproducer: min.y 218959117 overflowed min.y * width (UBSan) in the frame
    // buffer's base pointer.
    const auto crash = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "tests/fuzz/crashes/exr-window-origin.bin";
    auto result = image::readLinear(crash);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::parse);
}

TEST_CASE("an OpenEXR channel list that does not end at its declared size is refused", "[image]")
{
    // The fuzzers' reproducer: OpenEXR read the list past its 55 bytes, and so the next
    // attribute out of step with the size walk, and allocated 1.8 GB for it.
    const auto crash = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "tests/fuzz/crashes/exr-channel-list-overrun.bin";
    auto result = image::readLinear(crash);
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("OpenEXR channel list runs past its 55 bytes") != std::string::npos);
    // A real file whose channel list is declared 4 bytes longer than it is.
    std::string bytes = readAll(data / "hdr" / "studio.exr");
    const std::string attribute("channels\0chlist\0", 16);
    const auto at = bytes.find(attribute);
    REQUIRE(at != std::string::npos);
    const auto sizeAt = at + attribute.size();
    std::uint32_t size = 0;
    for (int i = 3; i >= 0; --i)
        size = size << 8 | static_cast<unsigned char>(bytes[sizeAt + std::size_t(i)]);
    size += 4;
    for (int i = 0; i < 4; ++i)
        bytes[sizeAt + std::size_t(i)] = static_cast<char>((size >> (8 * i)) & 0xff);
    const auto path = writeTemp("camhead-chlist.exr", bytes);
    result = image::readLinear(path);
    REQUIRE_FALSE(result);
    CHECK(result.error().message().find("OpenEXR channel list ends 4 bytes before its declared size") !=
          std::string::npos);
    std::filesystem::remove(path);
}
