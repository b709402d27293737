// Image files: the shared photo, an HDR map and a raw Bayer frame decode to linear light.
#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>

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
