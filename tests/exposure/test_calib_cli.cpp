// camhead-calib response end to end: a rendered bracket as PNG files in, response.json out; usage errors.
#include "bracket.hpp"
#include "camhead/image/image.hpp"
#include "../flash/command.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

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

TEST_CASE("camhead-calib intrinsics: the shared chessboard photos, and what it refuses", "[calib][target][cli]")
{
    const fs::path dir = scratch();
    // A rig of one 640x480 camera with a data-sheet guess for a lens: 60 degrees, centred.
    const fs::path rig = dir / "one.json";
    {
        std::ofstream f(rig);
        f << R"({"schema": "camhead-rig/1", "name": "one", "cameras": [{"id": "left", "model": "pinhole",
              "resolution": [640, 480], "fx": 554.0, "fy": 554.0, "cx": 319.5, "cy": 239.5,
              "distortion": [0, 0, 0, 0, 0], "rotation_ypr_deg": [0, 0, 0], "position_m": [0, 0, 0]}]})";
    }
    const fs::path photos = fs::path(CAMHEAD_DATA_DIR) / "calib/opencv-chessboard-left";
    std::string images;
    for (const auto& name : {"left01", "left02", "left03", "left04", "left05", "left06", "left07", "left08", "left09",
                             "left11", "left12", "left13", "left14"})
        images += " " + shellQuote((photos / (std::string(name) + ".jpg")).string());
    const fs::path out = dir / "cal.json";
    const std::string base = "intrinsics --rig " + shellQuote(rig.string()) + " --board 9x6:25 --out " + shellQuote(out.string());
    auto r = calibTool(base + " --images" + images + " --fit-k3 --square-pixels --json");
    INFO(r.output);
    if (r.status == 1 && r.output.find("without OpenCV") != std::string::npos) {
        CHECK_FALSE(fs::exists(out)); // a cross build: no calib3d, nothing written
    } else {
        REQUIRE(r.status == 0);
        const auto report = nlohmann::json::parse(r.output);
        CHECK(report["cameras"][0]["boards_found"] == 13);
        // left_intrinsics.yml (OpenCV's sample, the same 13 photos, aspect ratio fixed): fx = fy =
        // 535.916, cx 342.283, cy 235.571, RMS 0.393 px. Its corners were refined differently (its
        // RMS is twice ours, 0.186 px), so the fits differ by more than our standard deviations
        // (measured: fx -0.48 % at a sigma of 0.11 %, cx -0.05 px, cy -1.54 px at 0.70 px): the
        // bounds are 1 % and 2 px, which a wrong model, corner order or pixel convention breaks.
        const auto& cam = report["cameras"][0];
        const double fx = cam["fx"][1];
        CHECK(std::abs(fx / 535.916 - 1) < 0.01);
        CHECK(double(cam["fy"][1]) == Approx(fx));
        CHECK(std::abs(double(cam["cx"][1]) - 342.283) < 2);
        CHECK(std::abs(double(cam["cy"][1]) - 235.571) < 2);
        CHECK(double(cam["rms_px"]) < 0.5);
        CHECK(double(cam["sigma_fx_percent"]) < 0.5); // the sigmas of a usable calibration
        CHECK(double(cam["sigma_principal_px"][0]) < 1.5);
        CHECK(cam["view_rms_px"].size() == 13);
        std::ifstream written(out);
        const auto calibrated = nlohmann::json::parse(written);
        CHECK(std::abs(double(calibrated["cameras"][0]["fx"]) - fx) < 1e-6);
    }
    // Usage errors (exit 2, nothing written), checked before any image is read.
    fs::remove(out);
    for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
             {"intrinsics --rig " + shellQuote(rig.string()) + " --out x.json --images a.png", "--board"},
             {base + " --images a.png --frames d", "either --images"},
             {base, "either --images"},
             {base + " --frames d --camera left", "--camera goes with --images"},
             {"intrinsics --rig " + shellQuote(rig.string()) + " --board 2x6 --out x.json --images a.png", "outside 3..64"},
             {"intrinsics --rig " + shellQuote(rig.string()) + " --board 9x6:-4 --out x.json --images a.png", "square size"},
             {"intrinsics --rig " + shellQuote(rig.string()) + " --board 9by6 --out x.json --images a.png", "COLSxROWS"},
             {base + " --images a.png a.png", "given twice"},
             {base + " --images a.png --camera nobody", "no camera nobody"},
             {base + " --images a.png --report " + shellQuote(rig.string()), "--report names the --out or --rig"},
         }) {
        INFO(args);
        r = calibTool(args);
        CHECK(r.status == 2);
        CHECK(r.output.find(message) != std::string::npos);
    }
    CHECK_FALSE(fs::exists(out));
    // Photos without a board: nothing calibrated, exit 1, nothing written.
    std::string blanks;
    for (int i = 0; i < 3; ++i) {
        const fs::path file = dir / ("blank" + std::to_string(i) + ".png");
        REQUIRE(image::writePng(file, image::Image8{640, 480, 1, std::vector<std::uint8_t>(640 * 480, std::uint8_t(100 + 20 * i))}));
        blanks += " " + shellQuote(file.string());
    }
    r = calibTool(base + " --images" + blanks);
    CHECK(r.status == 1);
    CHECK_FALSE(fs::exists(out));
    // A photo of another size than the rig's camera.
    const fs::path small = dir / "small.png";
    REQUIRE(image::writePng(small, image::Image8{64, 48, 1, std::vector<std::uint8_t>(64 * 48, 128)}));
    r = calibTool(base + " --images " + shellQuote(small.string()));
    if (r.output.find("without OpenCV") == std::string::npos) {
        CHECK(r.status == 2); // checked as the photo is read
        CHECK(r.output.find("64x48") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(out));
}
