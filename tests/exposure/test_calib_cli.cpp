// camhead-calib response end to end: a rendered bracket as PNG files in, response.json out; usage errors.
#include "bracket.hpp"
#include "camhead/image/image.hpp"
#include "../flash/command.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace camhead;
using namespace camhead::exposure;
using camhead::test::shellQuote;

namespace {

camhead::test::CommandResult calibTool(const std::string& args)
{
    const std::string emulator = CAMHEAD_CALIB_EMULATOR;
    return camhead::test::runCommand((emulator.empty() ? "" : emulator + " ") +
                                     camhead::test::shellQuote(CAMHEAD_CALIB) + " " + args);
}

fs::path scratch()
{
    const fs::path dir = fs::path(CAMHEAD_BINARY_DIR) / "tests" / "exposure" / "calib-cli";
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

} // namespace

TEST_CASE("camhead-calib response recovers the curve from PNG brackets", "[exposure][response][cli]")
{
    const fs::path dir = scratch();
    hal::emu::SensorPhysics physics;
    physics.responseExponent = 0.6;
    const std::vector<double> times{1.0 / 64, 1.0 / 16, 1.0 / 4, 1, 4, 16, 64};
    const auto bracket = exposure::test::renderBracket(physics, times);
    std::string images, timeList;
    for (std::size_t j = 0; j < bracket.size(); ++j) {
        image::Image8 png{bracket[j].width, bracket[j].height, 1, {}};
        for (auto c : bracket[j].codes)
            png.samples.push_back(std::uint8_t(c >> 2)); // the top 8 of 10 bits
        const fs::path file = dir / ("b" + std::to_string(j) + ".png");
        REQUIRE(image::writePng(file, png));
        images += " " + shellQuote(file.string());
        std::ostringstream t;
        t.precision(17);
        t << times[j];
        timeList += " " + t.str();
    }
    const fs::path out = dir / "response.json";
    const auto run = calibTool("response --images" + images + " --times" + timeList +
                              " --lambda 30 --out " + shellQuote(out.string()));
    INFO(run.output);
    REQUIRE(run.status == 0);
    CHECK(run.output.find("1 channel(s), 256 levels") != std::string::npos);
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    auto curve = parseResponseJson(text.str(), out.string());
    REQUIRE(curve);
    CHECK(curve->levels == 256);
    const double rms = exposure::test::normalizedRms(*curve, physics, 25, 250);
    INFO("normalized RMS " << rms);
    CHECK(rms < 0.02);
}

TEST_CASE("camhead-calib usage and input errors", "[exposure][response][cli]")
{
    const fs::path dir = scratch();
    auto r = calibTool("response --images a.png b.png --times 1 --out x.json");
    CHECK(r.status == 2);
    CHECK(r.output.find("--times: 1 times for 2 images") != std::string::npos);
    r = calibTool("response --images a.png --times 1 --out x.json --bits 16");
    CHECK(r.status == 2);
    CHECK(r.output.find("--bits: 16 is not 8..12") != std::string::npos);
    r = calibTool("frobnicate");
    CHECK(r.status == 2);
    // --samples is capped (1e9 grew to 1.9 GB and ran on) and a whole number; -1 is usage.
    r = calibTool("response --images a.png b.png --times 1 2 --out x.json --samples 1e9");
    CHECK(r.status == 2);
    CHECK(r.output.find("--samples: \"1e9\" is not a whole decimal number") != std::string::npos);
    r = calibTool("response --images a.png b.png --times 1 2 --out x.json --samples 1000000000");
    CHECK(r.status == 2);
    CHECK(r.output.find("--samples: 1000000000 is outside 2..100000") != std::string::npos);
    r = calibTool("response --images a.png b.png --times 1 2 --out x.json --samples -1");
    CHECK(r.status == 2);
    CHECK(r.output.find("--samples: -1 is outside 2..100000") != std::string::npos);
    const std::string missing = (dir / "missing.png").string();
    r = calibTool("response --images " + shellQuote(missing) + " " + shellQuote(missing) +
                  " --times 1 2 --out " + shellQuote((dir / "r.json").string()));
    CHECK(r.status == 1);
    CHECK(r.output.find(missing) != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "r.json"));
}

TEST_CASE("camhead-calib --version and --json", "[exposure][response][cli]")
{
    const fs::path dir = scratch();
    auto r = calibTool("--version");
    CHECK(r.status == 0);
    CHECK(r.output.rfind("camhead-calib ", 0) == 0);
    CHECK(r.output.find("PL design panohead id ") != std::string::npos);
    r = calibTool("--version --json");
    CHECK(r.status == 0);
    CHECK(r.output.find("{\"designs\":") == 0);
    CHECK(r.output.find("\"program\":\"camhead-calib\"") != std::string::npos);
    // Errors are one JSON object on stdout, nothing else, with the same exit status.
    r = calibTool("--json response --images a.png --times 1 --out x.json --bits 16");
    CHECK(r.status == 2);
    CHECK(r.output == "{\"error\":\"--bits: 16 is not 8..12\",\"exit\":2,\"ok\":false}\n");
    const std::string missing = (dir / "missing.png").string();
    r = calibTool("response --json --images " + shellQuote(missing) + " --times 1 --out " +
                  shellQuote((dir / "r.json").string()));
    CHECK(r.status == 1);
    CHECK(r.output.rfind("{\"error\":\"parse: " + missing, 0) == 0);
    CHECK(r.output.find("\"ok\":false") != std::string::npos);
}
