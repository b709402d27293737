// Response recovery: Debevec-Malik on brackets rendered by an emulated sensor with a non-linear response.
#include "camhead/exposure/response.hpp"
#include "bracket.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace camhead;
using namespace camhead::exposure;
using camhead::exposure::test::normalizedRms;
using camhead::exposure::test::renderBracket;
namespace emu = camhead::hal::emu;

TEST_CASE("emulated sensor response: power curve and its inverse", "[exposure][response]")
{
    emu::SensorPhysics p;
    p.responseExponent = 0.5;
    CHECK(p.respond(0.25) == Approx(0.5));
    CHECK(p.inverseRespond(0.5) == Approx(0.25));
    CHECK(p.respond(2) == 1);
    p.responseExponent = 1;
    CHECK(p.respond(0.3) == Approx(0.3));
}

TEST_CASE("Debevec-Malik recovers the emulated sensor's non-linear response", "[exposure][response]")
{
    emu::SensorPhysics physics;
    physics.responseExponent = 0.6;
    const std::vector<double> times{1.0 / 64, 1.0 / 16, 1.0 / 4, 1, 4, 16, 64};
    const auto bracket = renderBracket(physics, times);
    ResponseOptions options;
    options.levels = 1024;
    options.lambda = 200;
    options.samples = 600;
    auto curve = recoverResponse(bracket, options);
    REQUIRE(curve);
    REQUIRE(curve->g.size() == 1);
    CHECK(curve->g[0][512] == 0);
    // Monotonic over the well-exposed codes.
    for (int z = 100; z < 1000; ++z)
        CHECK(curve->g[0][std::size_t(z)] > curve->g[0][std::size_t(z - 8)]);
    const double rms = normalizedRms(*curve, physics, 100, 1000);
    INFO("normalized RMS vs true curve " << rms);
    CHECK(rms < 0.02);
    // A linear fit of the same bracket would be far off: the test can fail.
    emu::SensorPhysics linear;
    CHECK(normalizedRms(*curve, linear, 100, 1000) > 0.05);
}

TEST_CASE("response file round trip and inverse tables", "[exposure][response]")
{
    emu::SensorPhysics physics;
    physics.responseExponent = 0.6;
    auto curve = recoverResponse(renderBracket(physics, {1.0 / 16, 1.0 / 4, 1, 4, 16}),
                                 ResponseOptions{1024, 100, 300});
    REQUIRE(curve);
    auto back = parseResponseJson(formatResponseJson(*curve), "r.json");
    REQUIRE(back);
    CHECK(back->levels == 1024);
    CHECK(back->g[0][700] == Approx(curve->g[0][700]));
    auto bad = parseResponseJson(R"({"format": "camhead-response", "version": 1, "levels": 8, "g": [[1, 2]]})", "bad.json");
    REQUIRE_FALSE(bad);
    CHECK(bad.error().message() == "bad.json: \"g\"[0] must hold 8 numbers");
    // Wrong member types and overflowing numbers are errors, not exceptions (type_error.302
    // and out_of_range.406 aborted whatever read the file).
    for (const char* text : {R"({"format": 5, "version": 1, "levels": 8, "g": []})",
                             R"({"format": "camhead-response", "version": "one", "levels": 8, "g": []})",
                             R"({"format": "camhead-response", "version": 1, "levels": 8, "lambda": "x", "g": []})",
                             R"({"format": "camhead-response", "version": 1, "levels": 1e999, "g": []})",
                             R"({"format": "camhead-response", "version": 1, "levels": 8, "g": [[1,2,3,4,5,6,7,1e999]]})",
                             "[1, 2]", "{\"format\": \"\xff\"}"}) {
        INFO(text);
        auto refused = parseResponseJson(text, "w.json");
        REQUIRE_FALSE(refused);
        CHECK(refused.error().message().rfind("w.json: ", 0) == 0);
    }
    // The table maps the top code to 1.0 and inverts the power curve in between.
    const auto table = inverseResponseTable(*curve, 10, 64);
    CHECK(table[1023] == (1u << 24));
    CHECK(table[4095] == table[1023]);
    CHECK(table[64] == 0);
    const double y = (600.0 - 64) / (1023 - 64);
    const double expected = physics.inverseRespond(y) / physics.inverseRespond(1.0);
    CHECK(table[600] / 16777216.0 == Approx(expected).epsilon(0.1));
    const auto lin = linearResponseTable(10, 64);
    CHECK(lin[1023] == (1u << 24));
    CHECK(lin[64] == 0);
    CHECK(lin[543] == std::uint32_t(std::llround((543.0 - 64) / 959 * 16777216.0)));
}

TEST_CASE("response recovery errors name the image", "[exposure][response]")
{
    std::vector<BracketImage> images{{2, 2, 1, {1, 2, 3, 4}, 1.0}, {2, 2, 1, {1, 2, 3, 4}, 1.0}};
    auto same = recoverResponse(images, {});
    REQUIRE_FALSE(same);
    CHECK(same.error().message() == "response: image 2 has the same exposure as image 1");
    images[1].exposure = 2;
    images[1].codes[0] = 300;
    auto range = recoverResponse(images, {});
    REQUIRE_FALSE(range);
    CHECK(range.error().message() == "response: image 2 has code 300 beyond 256 levels");
    images[1].width = 1;
    CHECK_FALSE(recoverResponse(images, {}));
}
