// camhead-calib response --plot: a rendered bracket in, the response chart as a PNG out.
#include "../flash/command.hpp"
#include "camhead/image/image.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace fs = std::filesystem;
using namespace camhead;
using camhead::test::shellQuote;

namespace {

camhead::test::CommandResult calibTool(const std::string& args)
{
    const std::string emulator = CAMHEAD_CALIB_EMULATOR;
    return camhead::test::runCommand((emulator.empty() ? "" : emulator + " ") + shellQuote(CAMHEAD_CALIB) + " " + args);
}

} // namespace

TEST_CASE("camhead-calib response --plot writes the response chart", "[pictures][response][cli]")
{
    const fs::path dir = fs::path(CAMHEAD_BINARY_DIR) / "tests" / "pictures" / "calib-plot";
    fs::remove_all(dir);
    fs::create_directories(dir);
    // A synthetic bracket: radiance rising across a 64x48 image over eight stops, seen
    // through a gamma 0.5 response at four exposure times two stops apart.
    std::string images, timeList;
    for (int j = 0; j < 4; ++j) {
        const double time = std::exp2(2.0 * j);
        image::Image8 png{64, 48, 1, std::vector<std::uint8_t>(64 * 48)};
        for (int y = 0; y < png.height; ++y)
            for (int x = 0; x < png.width; ++x) {
                const double radiance = std::exp2(-10.0 + 8.0 * (x + png.width * y) / (png.width * png.height));
                png.samples[std::size_t(y * png.width + x)] =
                    std::uint8_t(std::lround(255 * std::min(1.0, std::sqrt(radiance * time))));
            }
        const fs::path file = dir / ("b" + std::to_string(j) + ".png");
        REQUIRE(image::writePng(file, png));
        images += " " + shellQuote(file.string());
        timeList += " " + std::to_string(int(time));
    }
    const fs::path plot = dir / "response.png";
    const auto run = calibTool("response --images" + images + " --times" + timeList + " --out " +
                               shellQuote((dir / "response.json").string()) + " --plot " + shellQuote(plot.string()));
    INFO(run.output);
    REQUIRE(run.status == 0);
    CHECK(run.output.find(", plot ") != std::string::npos);
    auto chart = image::readPng8(plot);
    REQUIRE(chart);
    CHECK(chart->channels == 3);
    CHECK(chart->width >= 600);
    CHECK(chart->height >= 400);
    CHECK(chart->height <= 2000);
    // Mostly white paper with a grey curve and dark text: neither blank nor noise.
    std::size_t white = 0, dark = 0;
    for (std::size_t i = 0; i + 2 < chart->samples.size(); i += 3) {
        const int sum = chart->samples[i] + chart->samples[i + 1] + chart->samples[i + 2];
        white += sum == 3 * 255;
        dark += sum < 3 * 100;
    }
    const std::size_t pixels = chart->samples.size() / 3;
    CHECK(white > pixels / 2);
    CHECK(dark > 1000);

    // --plot needs a value, and a plot that cannot be written is a failure (exit 1).
    auto r = calibTool("response --images" + images + " --times" + timeList + " --out x.json --plot");
    CHECK(r.status == 2);
    CHECK(r.output.find("--plot needs a value") != std::string::npos);
    r = calibTool("response --images" + images + " --times" + timeList + " --out " +
                  shellQuote((dir / "r2.json").string()) + " --plot " + shellQuote((dir / "no" / "such" / "p.png").string()));
    CHECK(r.status == 1);
    CHECK(calibTool("--help").output.find("--plot FILE.png") != std::string::npos);
}
