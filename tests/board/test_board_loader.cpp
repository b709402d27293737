// Board files: the shipped boards load; every malformed one names file, path and problem.
#include "camhead/board/board.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/base/json.hpp"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <fstream>

using namespace camhead;
using namespace camhead::board;
using nlohmann::json;

namespace {

const std::filesystem::path bspDir = std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp";

json emuRing8()
{
    std::ifstream in(bspDir / "emu-ring8" / "board.json");
    return json::parse(in);
}

// Parse a variant of emu-ring8 as if it lived next to it (so the rig resolves).
Result<Board> parseVariant(const json& doc)
{
    return parseBoard(doc.dump(), bspDir / "emu-ring8" / "variant.json");
}

std::string errorOf(const json& doc)
{
    auto board = parseVariant(doc);
    REQUIRE_FALSE(board);
    CHECK(board.error().code() == Errc::parse);
    return board.error().message();
}

const std::string prefix = (bspDir / "emu-ring8" / "variant.json").string() + ": ";

} // namespace

TEST_CASE("emu-ring8 loads with eight IMX219 behind one switch", "[board]")
{
    auto board = loadBoard("emu-ring8", bspDir);
    REQUIRE(board);
    CHECK(board->emulated);
    CHECK(board->design == "panohead");
    REQUIRE(board->sensors.size() == 8);
    CHECK(board->sensors[5].muxChannel == 5);
    CHECK(board->sensors[5].address == 0x10);
    CHECK(board->sensors[5].receiver == "camrx5");
    CHECK(board->muxes.at(0).address == 0x70);
    CHECK(std::filesystem::exists(board->rig));
}

TEST_CASE("zcu104-ring8 maps every IP instance through UIO", "[board]")
{
    auto board = loadBoard("zcu104-ring8", bspDir);
    REQUIRE(board);
    CHECK_FALSE(board->emulated);
    CHECK(board->ipWindows.size() == 14);
    CHECK(board->i2cBuses.at(0).device == "/dev/i2c-3");
    CHECK(board->memory.udmabuf == "udmabuf-camhead");
}

TEST_CASE("an unknown board lists the boards there are", "[board]")
{
    auto board = loadBoard("emu-ring9", bspDir);
    REQUIRE_FALSE(board);
    CHECK(board.error().code() == Errc::not_found);
    CHECK(board.error().message().find("no board \"emu-ring9\"") == 0);
    CHECK(board.error().message().find("emu-ring8") != std::string::npos);
    CHECK(board.error().message().find("zcu104-ring8") != std::string::npos);
}

TEST_CASE("text that is not JSON is reported with its line and column", "[board]")
{
    auto board = parseBoard("{\"schema\": ", "x.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message().find("x.json: not valid JSON: parse error at line 1, column 12") == 0);
}

TEST_CASE("a sensor address above 0x7f names the JSON path", "[board]")
{
    auto doc = emuRing8();
    doc["sensors"][2]["address"] = "0x90";
    CHECK(errorOf(doc) == prefix + "$.sensors[2].address: 0x90 is above the maximum 0x7f");
}

TEST_CASE("a misspelt key inside memory, hdmi or an IP window is refused, not ignored", "[board]")
{
    auto doc = emuRing8();
    doc["memory"]["emu_szie"] = "0x1000000";
    CHECK(errorOf(doc) == prefix + "$.memory.emu_szie: unknown key");
    doc = emuRing8();
    doc["memory"]["udmabuf"] = "udmabuf0"; // a real board's key on an emulated one
    CHECK(errorOf(doc) == prefix + "$.memory.udmabuf: unknown key");
    doc = emuRing8();
    doc["hdmi"]["hpd_gipo"] = "HDMI_HPD";
    CHECK(errorOf(doc) == prefix + "$.hdmi.hpd_gipo: unknown key");
    doc = emuRing8();
    doc["ip"] = {{"stitcher", {{"uoi", "uio3"}}}};
    CHECK(errorOf(doc) == prefix + "$.ip.stitcher.uoi: unknown key");
    doc = emuRing8();
    doc["memory"]["description"] = "512 MiB of emulated DDR";
    CHECK(parseVariant(doc));
}

TEST_CASE("a board file with a key twice in one object is refused", "[board][json]")
{
    std::string text = emuRing8().dump(2);
    const auto at = text.find("\"emu_size\"");
    REQUIRE(at != std::string::npos);
    text.insert(at, "\"emu_size\": \"0x100000\",\n    ");
    auto board = parseBoard(text, bspDir / "emu-ring8" / "variant.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message() == prefix + "$.memory.emu_size: the key appears twice in its object");
}

TEST_CASE("two sensors at one address on one mux channel are refused", "[board]")
{
    auto doc = emuRing8();
    doc["sensors"][3]["channel"] = 2;
    CHECK(errorOf(doc) == prefix + "$.sensors[3].address: address 0x10 on bus \"cam-i2c\" "
                                   "channel 2 of \"cam-mux\" is taken by another sensor");
}

TEST_CASE("an unknown PL design lists the known ones", "[board]")
{
    auto doc = emuRing8();
    doc["design"] = "gigaeye";
    CHECK(errorOf(doc) == prefix + "$.design: unknown PL design \"gigaeye\" (known: panohead)");
}

TEST_CASE("a reference to an undeclared GPIO line is refused", "[board]")
{
    auto doc = emuRing8();
    doc["sensors"][0]["reset_gpio"] = "CAM0_RESET";
    CHECK(errorOf(doc) == prefix + "$.sensors[0].reset_gpio: no GPIO line named \"CAM0_RESET\" "
                                   "in $.gpio");
}

TEST_CASE("a sensor on a mux of another bus is refused", "[board]")
{
    auto doc = emuRing8();
    doc["i2c"].push_back({{"name", "aux-i2c"}});
    doc["sensors"][1]["bus"] = "aux-i2c";
    CHECK(errorOf(doc) ==
          prefix + "$.sensors[1].mux: mux \"cam-mux\" is on bus \"cam-i2c\", not \"aux-i2c\"");
}

TEST_CASE("missing required fields and wrong types are named", "[board]")
{
    auto doc = emuRing8();
    doc.erase("design");
    CHECK(errorOf(doc) == prefix + "$.design: missing");
    doc = emuRing8();
    doc["i2c"][0]["clock_hz"] = 250000;
    CHECK(errorOf(doc) == prefix + "$.i2c[0].clock_hz: 250000 Hz is not 100000, 400000 or 1000000");
    doc = emuRing8();
    doc["emulated"] = "yes";
    CHECK(errorOf(doc) == prefix + "$.emulated: expected true or false, got \"yes\"");
}

TEST_CASE("a receiver that is not a camrx instance is refused", "[board]")
{
    auto doc = emuRing8();
    doc["sensors"][4]["receiver"] = "stitcher";
    CHECK(errorOf(doc) ==
          prefix + "$.sensors[4].receiver: \"stitcher\" is not a camrx instance of design panohead");
    doc = emuRing8();
    doc["sensors"][4]["receiver"] = "camrx3";
    CHECK(errorOf(doc) == prefix + "$.sensors[4].receiver: receiver \"camrx3\" is used twice");
}

TEST_CASE("a real board must map every instance of its design", "[board]")
{
    std::ifstream in(bspDir / "zcu104-ring8" / "board.json");
    auto doc = json::parse(in);
    doc["ip"].erase("sysmon");
    auto board = parseBoard(doc.dump(), bspDir / "zcu104-ring8" / "variant.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message().find("$.ip: instance \"sysmon\" of design panohead has no "
                                       "window (uio or phys)") != std::string::npos);
    doc["ip"]["sysmon"] = {{"uio", "x"}, {"phys", "0x43cc0000"}};
    board = parseBoard(doc.dump(), bspDir / "zcu104-ring8" / "variant.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message().find("$.ip.sysmon: give exactly one of \"uio\" or \"phys\"") !=
          std::string::npos);
}

TEST_CASE("a missing rig file is refused", "[board]")
{
    auto doc = emuRing8();
    doc["rig"] = "nowhere.json";
    CHECK(errorOf(doc).find("$.rig: rig file ") != std::string::npos);
}

TEST_CASE("a number that overflows a double is a JSON error, not an abort", "[board]")
{
    auto doc = emuRing8();
    std::string text = doc.dump();
    const std::string clock = "\"clock_hz\":400000";
    REQUIRE(text.find(clock) != std::string::npos);
    text.replace(text.find(clock), clock.size(), "\"clock_hz\":1e999");
    auto board = parseBoard(text, "x.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().code() == Errc::parse);
    CHECK(board.error().message().find("x.json: not valid JSON: number overflow parsing '1e999'") == 0);
}

TEST_CASE("a string that is not UTF-8 in a wrong-type error is quoted, not thrown", "[board]")
{
    // The parser refuses ill-formed UTF-8 (and keeps its message ASCII); values built in
    // code can still hold it, and quoting them in an error must not throw.
    auto board = parseBoard("{\"schema\": \"y\xff\"}", "x.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message().find("x.json: not valid JSON: ") == 0);
    CHECK(board.error().message().find('\xff') == std::string::npos);
    JsonReader r("x.json");
    const json object = {{"emulated", std::string("y\xff")}};
    CHECK(r.boolean(object, "$", "emulated", false) == false);
    REQUIRE(r.failed());
    CHECK(r.error().message() == "x.json: $.emulated: expected true or false, got \"y\xef\xbf\xbd\"");
}

TEST_CASE("board numbers outside their physical range are refused", "[board]")
{
    auto doc = emuRing8();
    doc["i2c"][0]["clock_hz"] = 1e300;
    CHECK(errorOf(doc) == prefix + "$.i2c[0].clock_hz: expected a non-negative integer, got 1e+300");
    doc = emuRing8();
    doc["spi"] = {{{"name", "s"}, {"speed_hz", 0}}};
    CHECK(errorOf(doc) == prefix + "$.spi[0].speed_hz: 0 Hz is below the minimum 1000 Hz");
    doc = emuRing8();
    doc["spi"] = {{{"name", "s"}, {"bits_per_word", 0}}};
    CHECK(errorOf(doc) == prefix + "$.spi[0].bits_per_word: 0 is not a word size (1 to 32)");
    doc = emuRing8();
    doc["memory"]["emu_base"] = "0xfffffffffff00000";
    CHECK(errorOf(doc).find(prefix + "$.memory.emu_base: 0xfffffffffff00000 + emu_size") == 0);
}

TEST_CASE("a board file that never ends is refused at the text file cap", "[board]")
{
    auto board = loadBoardFile("/dev/zero");
    REQUIRE_FALSE(board);
    CHECK(board.error().code() == Errc::refused);
    CHECK(board.error().message() == "/dev/zero: larger than the limit of " +
                                         std::to_string(kMaxTextFileBytes) + " bytes");
}

TEST_CASE("a document nested deeper than the limit is refused before parsing", "[board][json]")
{
    // 100000 levels overflowed the stack in nlohmann's parser, destructor and dump().
    const std::string deep = "{\"frames\":\n" + std::string(100000, '[') + std::string(100000, ']') + "}";
    auto parsed = parseJsonDocument(deep, "d.json");
    REQUIRE_FALSE(parsed);
    CHECK(parsed.error().code() == Errc::parse);
    CHECK(parsed.error().message() == "d.json: not valid JSON: nested deeper than " +
                                          std::to_string(kMaxJsonDepth) + " levels at line 2");
    // Exactly the limit parses; brackets inside strings (and after escaped quotes) do not count.
    const std::string atLimit = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
    CHECK(parseJsonDocument(atLimit, "a.json"));
    const std::string inString = "{\"s\": \"\\\"" + std::string(1000, '[') + "\"}";
    CHECK(parseJsonDocument(inString, "s.json"));
    // nlohmann stops at a NUL byte: what follows it must not be ignored.
    auto nul = parseJsonDocument(std::string("{\"cmd\":\"status\"}\0garbage", 24), "n.json");
    REQUIRE_FALSE(nul);
    CHECK(nul.error().message() == "n.json: not valid JSON: a NUL byte at offset 16");
    // Two equal keys in one object: nlohmann keeps the last; the document is refused instead,
    // naming the key's path (array indices count values, nested objects and arrays too).
    auto twice = parseJsonDocument(R"({"a": [1, {"b": 2}, {"c": [0], "d": 1, "d": 2}]})", "t.json");
    REQUIRE_FALSE(twice);
    CHECK(twice.error().code() == Errc::parse);
    CHECK(twice.error().message() == "t.json: $.a[2].d: the key appears twice in its object");
    auto top = parseJsonDocument(R"({"x": {"y": 1}, "x": 3})", "x.json");
    REQUIRE_FALSE(top);
    CHECK(top.error().message() == "x.json: $.x: the key appears twice in its object");
    // Equal keys in different objects, and a scalar document, are fine.
    CHECK(parseJsonDocument(R"([{"k": 1}, {"k": 2}, {"o": {"k": 3}}])", "k.json"));
    CHECK(parseJsonDocument("5", "five.json"));

    // Through a board file: the value of clock_hz nested 100000 deep.
    auto doc = emuRing8();
    std::string text = doc.dump();
    const std::string clock = "\"clock_hz\":400000";
    REQUIRE(text.find(clock) != std::string::npos);
    text.replace(text.find(clock), clock.size(),
                 "\"clock_hz\":" + std::string(100000, '[') + std::string(100000, ']'));
    auto board = parseBoard(text, "x.json");
    REQUIRE_FALSE(board);
    CHECK(board.error().message().find("x.json: not valid JSON: nested deeper than 64 levels") == 0);
}

TEST_CASE("a long value quoted in an error is cut short", "[board][json]")
{
    auto doc = emuRing8();
    doc["i2c"][0]["clock_hz"] = json::array();
    for (int i = 0; i < 1000; ++i)
        doc["i2c"][0]["clock_hz"].push_back(i);
    const std::string message = errorOf(doc);
    const std::string start = prefix + "$.i2c[0].clock_hz: expected a non-negative integer, got [0,1,2,";
    CHECK(message.find(start) == 0);
    CHECK(message.size() < start.size() + 80);
    CHECK(message.substr(message.size() - 3) == "...");
}
