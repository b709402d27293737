// camhead-diag end to end against the emulated emu-ring8 head: golden outputs, every refusal,
// selftest PASS and the right FAIL line under each injected fault, --attach against camheadd.
#include "../flash/command.hpp"

#include "camhead/platform/faults.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <tuple>
#include <vector>
#include <unistd.h>

namespace fs = std::filesystem;
using camhead::test::CommandResult;
using camhead::test::runCommand;
using camhead::test::shellQuote;

namespace {

// camhead-diag ARGS (already quoted where needed), through the emulator in a cross build.
CommandResult diag(const std::string& args)
{
    const std::string emulator = CAMHEAD_DIAG_EMULATOR;
    return runCommand((emulator.empty() ? "" : emulator + " ") + shellQuote(CAMHEAD_DIAG) + " " + args +
                      " </dev/null");
}

CommandResult onRing8(const std::string& args) { return diag("--board emu-ring8 " + args); }

bool contains(const CommandResult& run, const std::string& text)
{
    return run.output.find(text) != std::string::npos;
}

std::string golden(const std::string& name)
{
    std::ifstream in(fs::path(CAMHEAD_SOURCE_DIR) / "tests" / "diag" / "golden" / name);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// Only stdout of camhead-diag ARGS (runCommand adds 2>&1 after the whole line, hence the group).
CommandResult stdoutOnly(const std::string& args)
{
    const std::string emulator = CAMHEAD_DIAG_EMULATOR;
    return runCommand("{ " + (emulator.empty() ? "" : emulator + " ") + shellQuote(CAMHEAD_DIAG) + " " + args +
                      " 2>/dev/null </dev/null; }");
}

// Only stdout: the golden outputs must not depend on stderr notes.
CommandResult stdoutOf(const std::string& args) { return stdoutOnly("--board emu-ring8 " + args); }

} // namespace

TEST_CASE("camhead-diag explains itself and each command, and rejects bad usage with exit 2", "[diag]")
{
    auto help = diag("--help");
    CHECK(help.status == 0);
    CHECK(contains(help, "commands: regs mem i2c spi gpio sensor fpga sysmon lut stream status selftest"));
    for (const char* command : {"regs", "mem", "i2c", "spi", "gpio", "sensor", "fpga", "sysmon", "lut",
                                "stream", "selftest"}) {
        auto run = diag(std::string(command) + " --help");
        INFO(command);
        CHECK(run.status == 0);
        CHECK(contains(run, std::string("usage: camhead-diag ") + command));
    }
    CHECK(diag("").status == 2);
    CHECK(onRing8("frobnicate").status == 2);
    CHECK(onRing8("regs list --bogus").status == 2);
    CHECK(diag("regs list sysid").status == 2); // neither --board nor --attach
    CHECK(diag("--board emu-ring8 --attach /tmp/x regs list").status == 2);
    CHECK(diag("--attach /tmp/x i2c detect cam-i2c").status == 2);
    CHECK(onRing8("regs").status == 2);
    CHECK(onRing8("regs write sysid.SCRATCH").status == 2);
    CHECK(onRing8("i2c get cam-i2c 0x80").status == 2);
    auto unknown = onRing8("--emu-fault nonsense:1 regs list");
    CHECK(unknown.status == 2);
    CHECK(contains(unknown, "--emu-fault 'nonsense:1': unknown fault (" + camhead::platform::faultNames() + ")"));
    CHECK(onRing8("--emu-fault sensor-nack:9 regs list").status == 2); // no slot 9 on emu-ring8
    CHECK(onRing8("--emu-fault mux-stuck:no-mux regs list").status == 2);
    CHECK(onRing8("--emu-fault sensor-die:3 regs list").status == 2); // sensor-die takes CAM@FRAME
    auto badFault = onRing8("--emu-fault ignore-writes:sysid.NOPE regs list");
    CHECK(badFault.status == 2);
    CHECK(contains(badFault, "sysid has no register NOPE"));
}

TEST_CASE("camhead-diag --help and camheadd --help list every fault of the one registry", "[diag]")
{
    const auto help = diag("--help");
    REQUIRE(help.status == 0);
    CHECK(contains(help, camhead::platform::faultHelp()));
    for (const auto& kind : camhead::platform::faultKinds())
        CHECK(contains(help, "  " + std::string(kind.syntax) + " "));
#ifdef CAMHEAD_DAEMON
    const auto daemon = runCommand(shellQuote(CAMHEAD_DAEMON) + " --help </dev/null");
    CHECK(daemon.status == 0);
    CHECK(daemon.output.find(camhead::platform::faultHelp()) != std::string::npos);
#endif
}

TEST_CASE("--version names the program, the project version and the PL design it expects", "[diag]")
{
    auto run = diag("--version");
    CHECK(run.status == 0);
    CHECK(run.output.rfind("camhead-diag 0.", 0) == 0);
    CHECK(contains(run, "PL design panohead id 0x50414e01"));
    auto json = nlohmann::json::parse(diag("--json --version").output);
    CHECK(json["program"] == "camhead-diag");
    CHECK(json["designs"][0]["name"] == "panohead");
}

TEST_CASE("--json: every failure is a JSON document on stdout with ok false, the exit code and the error", "[diag]")
{
    struct Case {
        const char* args;
        int exit;
        const char* error;
    };
    const Case cases[] = {
        {"--json", 2, "missing command"},
        {"--json regs list sysid", 2, "give exactly one of --board NAME|PATH"},
        {"--json --board emu-ring8 frobnicate", 2, "unknown command 'frobnicate'"},
        {"--json --board emu-ring8 regs list --bogus", 2, "unknown option --bogus"},
        {"--json --board emu-ring8 --emu-fault nonsense:1 regs list", 2, "nonsense:1"},
        {"--board no-such-board --json regs list", 2, "no-such-board"},
        {"--json --board emu-ring8 regs read sysid.NOPE", 1, "sysid (sysid) has no register 'NOPE'"},
        {"--json --board emu-ring8 regs write sysid.MAGIC 0 -y", 1, "refused: sysid.MAGIC is read-only (ro)"},
        {"--json --board emu-ring8 regs write sysid.CTRL.IRQ_ENABLE 2 -y", 2, "is not a value of sysid.CTRL.IRQ_ENABLE"},
        {"--json --board emu-ring8 mem dump 0xffffffffffffff00 w 256", 2, "runs past the end of the 64-bit address space"},
        {"--json --board emu-ring8 sensor info 0", 1, "use --bringup"},
        {"--json --board emu-ring8 --timeout-ms 100 fpga info", 2, "--timeout-ms needs --usb or --attach"},
        {"--json --attach /nonexistent/camheadd.sock status", 1, "cannot connect"},
        {"--json edid /nonexistent.bin", 1, "/nonexistent.bin"},
    };
    for (const auto& c : cases) {
        INFO(c.args);
        auto run = stdoutOnly(c.args);
        INFO(run.output);
        CHECK(run.status == c.exit);
        // One line, one object: nothing else on stdout.
        REQUIRE(!run.output.empty());
        CHECK(run.output.find('\n') == run.output.size() - 1);
        auto doc = nlohmann::json::parse(run.output, nullptr, false);
        REQUIRE(doc.is_object());
        CHECK(doc["ok"] == false);
        CHECK(doc["exit"] == c.exit);
        CHECK(doc["error"].get<std::string>().find(c.error) != std::string::npos);
    }
    // A command whose document is printed and then fails carries its result and the failure.
    auto selftest = nlohmann::json::parse(stdoutOf("--json --emu-fault stuck-low:sysid.SCRATCH:0x10 selftest").output);
    CHECK(selftest["failed"] == 1);
    CHECK(selftest["ok"] == false);
    CHECK(selftest["exit"] == 1);
    auto other = nlohmann::json::parse(stdoutOf("--json --emu-fault hw-set:sysid.DESIGN_ID=0x12345678 fpga info").output);
    CHECK(other["matches"] == false);
    CHECK(other["ok"] == false);
    // Success leaves the document as it was.
    auto fine = nlohmann::json::parse(stdoutOf("--json regs read sysid.MAGIC").output);
    CHECK(!fine.contains("ok"));
    CHECK(fine["value"] == 0x43414d48u);
}

TEST_CASE("an unknown board is named in the error, a configuration error (exit 2, as camheadd)", "[diag]")
{
    auto run = diag("--board no-such-board regs list");
    CHECK(run.status == 2);
    CHECK(contains(run, "no-such-board"));
    run = diag("--board /dev/zero regs list");
    CHECK(run.status == 2);
    CHECK(contains(run, "/dev/zero: larger than the limit"));
}

TEST_CASE("regs list sysid prints one register per line like the golden file", "[diag]")
{
    auto run = stdoutOf("regs list sysid");
    REQUIRE(run.status == 0);
    CHECK(run.output == golden("regs_list_sysid.txt"));
}

TEST_CASE("regs list --json carries fields and enum names", "[diag]")
{
    auto run = stdoutOf("--json regs list stitcher");
    REQUIRE(run.status == 0);
    auto doc = nlohmann::json::parse(run.output);
    bool found = false;
    for (const auto& reg : doc["registers"])
        if (reg["name"] == "stitcher.CTRL")
            for (const auto& field : reg["fields"])
                if (field["name"] == "BLEND") {
                    CHECK(field["enums"]["FEATHER"] == 1);
                    found = true;
                }
    CHECK(found);
}

TEST_CASE("regs read prints registers in hex and fields with their enum names", "[diag]")
{
    CHECK(stdoutOf("regs read sysid.MAGIC").output == "0x43414d48\n");
    CHECK(stdoutOf("regs read sysid.VERSION.MAJOR").output == "1\n");
    CHECK(stdoutOf("regs read stitcher.ERR_CODE.CODE").output == "0 (NONE)\n");
    auto json = nlohmann::json::parse(stdoutOf("--json regs read sysid.CAPS").output);
    CHECK(json["fields"]["CAMERAS"]["value"] == 8);
    CHECK(json["address"] == 0x43c00010u);
}

TEST_CASE("regs write prints the read-back and logs the write on stderr", "[diag]")
{
    auto run = onRing8("regs write sysid.SCRATCH 0xdeadbeef -y");
    CHECK(run.status == 0);
    CHECK(contains(run, "0xdeadbeef\n"));
    CHECK(contains(run, "camhead-diag: write sysid.SCRATCH (0x43c00014) = 0xdeadbeef: register 0x00000000 -> "
                        "wrote 0xdeadbeef, read back 0xdeadbeef"));
    // A field by enum name, read-modify-write of the other fields.
    auto field = onRing8("regs write camrx1.PIXEL_FORMAT.FORMAT RAW12 -y");
    CHECK(field.status == 0);
    CHECK(contains(field, "2 (RAW12)"));
}

TEST_CASE("regs write refuses read-only registers, values that do not fit and unknown names", "[diag]")
{
    auto ro = onRing8("regs write sysid.MAGIC 0 -y");
    CHECK(ro.status == 1);
    CHECK(contains(ro, "refused: sysid.MAGIC is read-only (ro)"));
    auto roField = onRing8("regs write sysid.VERSION.MAJOR 2 -y");
    CHECK(roField.status == 1);
    CHECK(contains(roField, "read-only"));
    auto wide = onRing8("regs write sysid.CTRL.IRQ_ENABLE 2 -y");
    CHECK(wide.status == 2);
    CHECK(contains(wide, "is not a value of sysid.CTRL.IRQ_ENABLE (1 bits)"));
    auto badEnum = onRing8("regs write camrx0.PIXEL_FORMAT.FORMAT RAW99 -y");
    CHECK(badEnum.status == 2);
    CHECK(contains(badEnum, "or one of: RAW8 RAW10 RAW12"));
    auto unknown = onRing8("regs read camrx9.CTRL");
    CHECK(unknown.status == 1);
    CHECK(contains(unknown, "has no instance 'camrx9'"));
    auto noField = onRing8("regs read sysid.CTRL.NOPE");
    CHECK(noField.status == 1);
    CHECK(contains(noField, "sysid.CTRL has no field 'NOPE'"));
}

TEST_CASE("write-only fields are not read, and writing them reports no false mismatch", "[diag]")
{
    auto read = onRing8("regs read sysid.CTRL.SOFT_RESET");
    CHECK(read.status == 1);
    CHECK(contains(read, "is write-only"));
    CHECK(onRing8("regs write sysid.CTRL.SOFT_RESET 1 -y").status == 0);
}

TEST_CASE("a W1C field write sends only that bit, leaving the other pending bits set", "[diag]")
{
    // FRAME_SYNC and STITCH_DONE pending; clearing FRAME_SYNC must leave STITCH_DONE.
    auto run = onRing8("--emu-fault hw-set:sysid.IRQ_STATUS=0x5 regs write sysid.IRQ_STATUS.FRAME_SYNC 1 -y");
    CHECK(run.status == 0);
    CHECK(contains(run, "(write 1 to clear): register 0x00000005 -> wrote 0x00000001, read back 0x00000004"));
}

TEST_CASE("regs dump decodes every field with enum names and skips read-clear registers", "[diag]")
{
    auto sysid = stdoutOf("regs dump sysid");
    CHECK(sysid.status == 0);
    CHECK(sysid.output.find("sysid.VERSION              0x0008 0x00010000\n    PATCH              = 0\n"
                            "    MINOR              = 0\n    MAJOR              = 1\n") != std::string::npos);
    auto stitcher = stdoutOf("regs dump stitcher");
    CHECK(stitcher.output.find("    CODE               = 0 (NONE)") != std::string::npos);
    CHECK(stitcher.output.find("stitcher.RESPONSE_DATA     0x00c4 (write-only)") != std::string::npos);
    auto scanout = stdoutOf("regs dump scanout");
    CHECK(scanout.output.find("scanout.UNDERRUN_COUNT     0x001c (read clears it; --all reads it)") !=
          std::string::npos);
}

TEST_CASE("regs watch samples on the virtual clock", "[diag]")
{
    auto run = stdoutOf("regs watch sysid.FSYNC_COUNT --count 3 --interval 50");
    CHECK(run.status == 0);
    CHECK(run.output == "       0 ms  0x00000000\n      50 ms  0x00000000\n     100 ms  0x00000000\n");
    CHECK(onRing8("regs watch sysid.FSYNC_COUNT --interval 0").status == 2);
}

TEST_CASE("mem reads and writes inside the declared windows and refuses the rest", "[diag]")
{
    CHECK(stdoutOf("mem read 0x43c00000").output == "0x43414d48\n");
    CHECK(stdoutOf("mem read 0x43c00001 b").output == "0x4d\n");
    CHECK(stdoutOf("mem read 0x43c00002 h").output == "0x4341\n");
    auto ddr = onRing8("mem write 0x10000010 h 0xbeef -y");
    CHECK(ddr.status == 0);
    CHECK(contains(ddr, "camhead-diag: write 0x10000010 = 0xbeef (h), read back 0xbeef"));
    auto outside = onRing8("mem read 0x50000000");
    CHECK(outside.status == 1);
    CHECK(contains(outside, "is outside the board's declared windows"));
    auto forced = onRing8("--force mem read 0x50000000");
    CHECK(forced.status == 1);
    CHECK(contains(forced, "nothing is there in the emulated head"));
    auto narrow = onRing8("mem write 0x43c00014 b 1 -y");
    CHECK(narrow.status == 1);
    CHECK(contains(narrow, "IP windows take 32-bit writes only"));
    auto unaligned = onRing8("mem read 0x43c00002");
    CHECK(unaligned.status == 1);
    CHECK(contains(unaligned, "is not aligned"));
    auto dump = stdoutOf("mem dump 0x43c00000 16");
    CHECK(dump.output == "0x43c00000: 43414d48 50414e01 00010000 00000000  |HMAC.NAP........|\n");
}

TEST_CASE("mem refuses ranges that wrap past 2^64 or leave their window, before reading anything", "[diag]")
{
    // The end used to be computed modulo 2^64: 0xffffffffffffff00 + 256 = 0 was "inside" the first
    // window, and the dump printed ???????? and exited 0.
    auto wrap = onRing8("mem dump 0xffffffffffffff00 w 256");
    CHECK(wrap.status == 2);
    CHECK(contains(wrap, "camhead-diag mem: 0xffffffffffffff00+256 runs past the end of the 64-bit address space"));
    CHECK(!contains(wrap, "????????"));
    CHECK(onRing8("--force mem dump 0xfffffffffffffff0 w 32").status == 2);
    auto ip = onRing8("mem dump 0x43c0fff0 64");
    CHECK(ip.status == 2);
    CHECK(contains(ip, "0x43c0fff0+64 starts in sysid (0x43c00000+0x10000) and runs past its end"));
    auto ddr = onRing8("mem dump 0x2ffffff0 64");
    CHECK(ddr.status == 2);
    CHECK(contains(ddr, "starts in the emulated DDR (0x10000000+0x20000000) and runs past its end"));
    // The last word of the address space ends at 2^64, one past what 64 bits hold; the word
    // before it is merely outside every window.
    CHECK(onRing8("mem read 0xfffffffffffffffc").status == 2);
    auto last = onRing8("mem read 0xfffffffffffffff8");
    CHECK(last.status == 1);
    CHECK(contains(last, "is outside the board's declared windows"));
    // Ending exactly at a window's end is fine.
    CHECK(stdoutOf("mem dump 0x2ffffff0 16").status == 0);
}

TEST_CASE("i2c detect prints the i2cdetect grid of the bus and of a switch channel", "[diag]")
{
    auto root = stdoutOf("i2c detect cam-i2c");
    REQUIRE(root.status == 0);
    CHECK(root.output == golden("i2c_detect_root.txt"));
    auto channel = stdoutOf("--bringup i2c detect cam-i2c --mux 3");
    REQUIRE(channel.status == 0);
    CHECK(channel.output == golden("i2c_detect_ch3.txt"));
    auto json = nlohmann::json::parse(stdoutOf("--json --bringup i2c detect cam-i2c --mux cam-mux:5").output);
    CHECK(json["bus"] == "cam-i2c/cam-mux.ch5");
    CHECK(json["addresses"] == nlohmann::json::array({0x10, 0x39, 0x70}));
    CHECK(onRing8("i2c detect no-bus").status == 1);
    CHECK(onRing8("i2c detect cam-i2c --mux 9").status == 1);
}

TEST_CASE("i2c get/set/dump reach a sensor through its switch channel with 16-bit registers", "[diag]")
{
    CHECK(stdoutOf("--bringup i2c get cam-i2c 0x10 0x0000 --reg16 --mux 3").output == "0x02\n");
    CHECK(stdoutOf("--bringup i2c get cam-i2c 0x10 0x0001 --reg16 --mux 3").output == "0x19\n");
    auto unpowered = onRing8("i2c get cam-i2c 0x10 0x0000 --reg16 --mux 3");
    CHECK(unpowered.status == 1);
    CHECK(contains(unpowered, "not acknowledged"));
    auto set = onRing8("--bringup i2c set cam-i2c 0x10 0x0600 0x02 --reg16 --mux 2 -y");
    CHECK(set.status == 0);
    CHECK(contains(set, "camhead-diag: write cam-i2c/cam-mux.ch2@0x10 register 0x0600 = 0x02, read back 0x02"));
    auto dump = stdoutOf("--bringup i2c dump cam-i2c 0x10 --reg16 --mux 0");
    CHECK(dump.status == 0);
    CHECK(dump.output.rfind("       0  1  2  3  4  5  6  7  8  9  a  b  c  d  e  f    0123456789abcdef\n"
                            "0000: 02 19 ", 0) == 0);
}

TEST_CASE("gpio lists the board's lines and gets and sets them by name", "[diag]")
{
    auto list = stdoutOf("--bringup gpio list");
    CHECK(list.status == 0);
    CHECK(list.output.find("CAM0_PWR_EN        emu-gpio                1  [camheadd]") != std::string::npos);
    CHECK(list.output.find("I2C_MUX_RESET_N    emu-gpio     active-low 0  [camheadd]") != std::string::npos);
    CHECK(stdoutOf("--bringup gpio get CAM3_XCLR").output == "1\n");
    CHECK(stdoutOf("gpio get CAM3_XCLR").output == "0\n");
    auto set = onRing8("gpio set FSYNC_TRIGGER 1 -y");
    CHECK(set.status == 0);
    CHECK(contains(set, "camhead-diag: write gpio FSYNC_TRIGGER = 1"));
    auto unknown = onRing8("gpio get NOPE");
    CHECK(unknown.status == 1);
    CHECK(contains(unknown, "has no GPIO line 'NOPE'"));
    CHECK(onRing8("gpio set CAM0_XCLR 2").status == 2);
}

TEST_CASE("sensor commands go through the slot's bus, switch channel and address", "[diag]")
{
    auto list = stdoutOf("--bringup sensor list");
    CHECK(list.output.find("slot 3 imx219   cam-i2c/cam-mux.ch3@0x10   camrx3  chip id 0x0219") !=
          std::string::npos);
    CHECK(list.status == 0);
    // Unpowered (no bring-up): said so, and not a success.
    auto down = onRing8("sensor list");
    CHECK(down.status == 1);
    CHECK(contains(down, "slot 0 imx219   cam-i2c/cam-mux.ch0@0x10   camrx0  powered off, use --bringup\n"));
    CHECK(!contains(down, "no answer"));
    CHECK(contains(down, "camhead-diag: 8 of 8 sensors powered off (the reset state): use --bringup"));
    auto downJson = nlohmann::json::parse(stdoutOf("--json sensor list").output);
    CHECK(downJson["powered"] == false);
    CHECK(downJson["sensors"][0]["state"] == "powered off");
    CHECK(downJson["ok"] == false);
    CHECK(downJson["exit"] == 1);
    // Powered, one sensor silent: "no answer" for it alone.
    auto nack = onRing8("--emu-fault sensor-nack:3 --bringup sensor list");
    CHECK(nack.status == 1);
    CHECK(contains(nack, "slot 3 imx219   cam-i2c/cam-mux.ch3@0x10   camrx3  no answer\n"));
    CHECK(contains(nack, "1 of 8 sensors not up"));
    CHECK(stdoutOf("--bringup sensor get 4 0x0000 --bytes 2").output == "0x0219\n");
    // Registers by the names of the part's map (hal/chips/imx219.json), at their own width.
    CHECK(stdoutOf("--bringup sensor get 4 CHIP_ID").output == "0x0219\n");
    CHECK(stdoutOf("--bringup sensor get 4 chip_id").output == "0x0219\n");
    CHECK(stdoutOf("--bringup sensor get 4 0x0000 --bytes 1").output == "0x02\n");
    auto named = nlohmann::json::parse(stdoutOf("--json --bringup sensor get 4 FRAME_LENGTH_LINES").output);
    CHECK(named["name"] == "FRAME_LENGTH_LINES");
    CHECK(named["register"] == 0x160);
    CHECK(named["value"] == 0x0dc6);
    auto readOnly = onRing8("--bringup sensor set 4 CHIP_ID 1 -y");
    CHECK(readOnly.status == 2);
    CHECK(contains(readOnly, "CHIP_ID is read-only"));
    auto unknown = onRing8("--bringup sensor get 4 CHIPID");
    CHECK(unknown.status == 2);
    CHECK(contains(unknown, "'CHIPID' is neither a register of the imx219 map"));
    CHECK(onRing8("--bringup sensor get 4 DIGITAL_GAIN --bytes 3").status == 0); // explicit width wins
    // An option the subcommand or command does not use is refused, not ignored.
    auto listBytes = onRing8("sensor list --bytes 9");
    CHECK(listBytes.status == 2);
    CHECK(contains(listBytes, "--bytes applies to get and set, not to list"));
    auto foreign = onRing8("sensor list --count 3");
    CHECK(foreign.status == 2);
    CHECK(contains(foreign, "--count is not an option of 'sensor' (it takes --bytes)"));
    CHECK(contains(onRing8("fpga --lut x"), "--lut is not an option of 'fpga' (it takes none)"));
    auto written = onRing8("--bringup sensor set 4 coarse_integration_time 0x123 -y");
    CHECK(written.status == 0);
    CHECK(contains(written, "register COARSE_INTEGRATION_TIME (0x015a) = 0x0123, read back 0x0123"));
    auto dump = stdoutOf("--bringup sensor regs 4").output;
    CHECK(dump.find("0x0000 CHIP_ID                    0x0219") != std::string::npos);
    CHECK(dump.find("0x0600 TEST_PATTERN") != std::string::npos);
    auto dumpJson = nlohmann::json::parse(stdoutOf("--json --bringup sensor regs 4").output);
    CHECK(dumpJson["registers"].size() >= 15);
    CHECK(dumpJson["registers"][0]["name"] == "CHIP_ID");
    CHECK(onRing8("--bringup sensor regs").status == 2);
    auto info = stdoutOf("--bringup sensor info 1");
    CHECK(info.output.find("slot 1 imx219 at cam-i2c/cam-mux.ch1@0x10, chip id 0x0219") != std::string::npos);
    CHECK(info.output.find("standby") != std::string::npos);
    auto exposure = onRing8("--bringup sensor exposure 2 5000 -y");
    CHECK(exposure.status == 0);
    CHECK(contains(exposure, "camhead-diag: write sensor 2 exposure 5000 us = "));
    CHECK(!contains(exposure, "5000.000000"));
    auto json = nlohmann::json::parse(stdoutOf("--json --bringup sensor exposure 2").output);
    CHECK(json["exposure_us"].get<double>() > 0);
    auto unpowered = onRing8("sensor info 0");
    CHECK(unpowered.status == 1);
    CHECK(contains(unpowered, "use --bringup"));
    CHECK(onRing8("sensor info 9").status == 1);
}

TEST_CASE("sensor reaches a CMV12000 on SPI by the names of its map, beside IMX219s on I2C", "[diag]")
{
    const std::string board = "--board emu-mixed4 ";
    auto list = diag(board + "--bringup sensor list");
    INFO(list.output);
    CHECK(list.status == 0);
    CHECK(contains(list, "slot 2 imx219   cam-i2c1/cam-mux1.ch0@0x10 camrx2  chip id 0x0219\n"));
    CHECK(contains(list, "slot 3 cmv12000 cmv-spi                    camrx3  up\n"));
    // In the reset state the CMV12000 is powered off like the IMX219s, not a fault.
    auto off = diag(board + "sensor list");
    CHECK(off.status == 1);
    CHECK(contains(off, "4 of 4 sensors powered off (the reset state): use --bringup"));
    // Exp_time spans two 16-bit addresses, low word first: read and written whole.
    CHECK(stdoutOnly(board + "--bringup sensor get 3 Training_pattern").output == "0x0055\n");
    auto set = diag(board + "--bringup sensor set 3 exp_time 0x123456 -y");
    CHECK(set.status == 0);
    CHECK(contains(set, "register Exp_time (0x47) = 0x00123456, read back 0x00123456"));
    auto dump = stdoutOnly(board + "--bringup sensor regs 3").output;
    CHECK(dump.find("0x59 Training_pattern           0x0055     Pattern=85") != std::string::npos);
    auto json = nlohmann::json::parse(stdoutOnly(board + "--json --bringup sensor regs 3").output);
    CHECK(json["part"] == "cmv12000");
    CHECK(json["where"] == "cmv-spi");
    // Names are the part's: an IMX219 register is not one of the CMV12000's.
    auto wrong = diag(board + "--bringup sensor get 3 CHIP_ID");
    CHECK(wrong.status == 2);
    CHECK(contains(wrong, "'CHIP_ID' is neither a register of the cmv12000 map"));
    CHECK(diag(board + "--bringup sensor get 3 0x80").status == 2); // 7-bit addresses
    auto info = diag(board + "--bringup sensor info 3");
    CHECK(info.status == 1);
    CHECK(contains(info, "part cmv12000 has get, set and regs"));
    // Unpowered, MISO reads all ones: that is no answer, not a register value (attacker finding).
    auto silent = diag(board + "sensor get 3 Training_pattern");
    CHECK(silent.status == 1);
    CHECK(contains(silent, "does not answer (MISO reads all ones"));
    CHECK(diag(board + "sensor regs 3").status == 1);
    // An access may not run past the last address (it used to wrap to register 0).
    auto past = diag(board + "--bringup sensor get 3 0x7f --bytes 4");
    CHECK(past.status == 2);
    CHECK(contains(past, "run past the cmv12000's last register address 0x7f"));
    CHECK(diag("--board emu-ring8 --bringup sensor get 0 0xffff --bytes 2").status == 2);
    // A write spanning a read-only register is refused before anything is written.
    auto spans = diag(board + "--bringup sensor set 3 0x7e 0x00050000 --bytes 4 -y");
    CHECK(spans.status == 2);
    CHECK(contains(spans, "Temp_sensor is read-only"));
    auto nan = diag(board + "--bringup sensor set 3 Training_pattern 5x -y");
    CHECK(nan.status == 2);
    CHECK(contains(nan, "'5x' is not a number"));
}

TEST_CASE("sensor list shows kernel cameras as theirs, not as sensors that are down", "[diag]")
{
    auto list = diag("--board emu-ring8-v4l2 --bringup sensor list");
    INFO(list.output);
    CHECK(list.status == 0);
    CHECK(contains(list, "slot 2 imx219   v4l2 "));
    CHECK(contains(list, "kernel camera (camheadd streams it; v4l2-ctl for its controls)"));
    auto json = nlohmann::json::parse(stdoutOnly("--board emu-ring8-v4l2 --json --bringup sensor list").output);
    CHECK(json["kernel"] == 2);
    CHECK(json["up"] == 6);
    auto get = diag("--board emu-ring8-v4l2 --bringup sensor get 2 CHIP_ID");
    CHECK(get.status == 1);
    CHECK(contains(get, "camera slot 2 is a kernel camera (v4l2 "));
}

TEST_CASE("fpga info decodes the identity block and fails on another design", "[diag]")
{
    auto info = stdoutOf("fpga info");
    CHECK(info.status == 0);
    CHECK(info.output.find("design id   0x50414e01 (panohead)\nversion     1.0.0\n") != std::string::npos);
    CHECK(info.output.find("expected    panohead 1.0.0: matches") != std::string::npos);
    auto other = stdoutOf("--emu-fault hw-set:sysid.DESIGN_ID=0x12345678 fpga info");
    CHECK(other.status == 1);
    CHECK(other.output.find("0x12345678 (unknown design)") != std::string::npos);
    CHECK(other.output.find("MISMATCH") != std::string::npos);
}

TEST_CASE("sysmon converts the XADC codes", "[diag]")
{
    auto run = stdoutOf("sysmon");
    CHECK(run.status == 0);
    CHECK(run.output.find("temperature   45.0 C") != std::string::npos);
    CHECK(run.output.find("VCCAUX       1.800 V") != std::string::npos);
    CHECK(run.output.find("alarms      none") != std::string::npos);
}

TEST_CASE("spi, lut and stream commands report what the board does not have", "[diag]")
{
    auto spi = onRing8("spi xfer cmv-spi 9f00");
    CHECK(spi.status == 1);
    CHECK(contains(spi, "has no SPI device 'cmv-spi' (it has none)"));
    CHECK(onRing8("spi xfer cmv-spi 9f0").status == 1); // the device is checked first
    auto lut = onRing8("lut verify");
    CHECK(lut.status == 1);
    CHECK(contains(lut, "no LUT loaded (LUT_SIZE is 0)"));
    auto stats = stdoutOf("stream stats");
    CHECK(stats.status == 0);
    CHECK(stats.output.find("camrx7             0 idle     -") != std::string::npos);
    CHECK(stats.output.find("frame sync 0 triggers, stitcher 0 frames, stitcher error NONE") != std::string::npos);
}

TEST_CASE("selftest passes on a healthy emulated head", "[diag]")
{
    auto run = stdoutOf("selftest");
    INFO(run.output);
    CHECK(run.status == 0);
    for (const char* check : {"ro-reset", "scratch", "bus-scan", "sensor-ids", "lut-crc", "frame-counters", "irq"})
        CHECK(run.output.find(std::string(check) + std::string(15 - std::strlen(check), ' ') + " PASS") !=
              std::string::npos);
    CHECK(run.output.find("selftest on emu-ring8: 7 passed, 0 failed") != std::string::npos);
    auto json = nlohmann::json::parse(stdoutOf("--json selftest").output);
    CHECK(json["failed"] == 0);
    CHECK(json["checks"].size() == 7);
}

TEST_CASE("selftest fails with the right line under each injected fault", "[diag]")
{
    struct Case {
        const char* fault;
        const char* line;
    };
    const Case cases[] = {
        {"sensor-nack:3", "bus-scan        FAIL   cam-i2c/cam-mux.ch3: no answer at 0x10 ($.sensors[3])"},
        {"sensor-nack:3", "sensor-ids      FAIL   slot 3 imx219 at cam-i2c/cam-mux.ch3@0x10:"},
        {"sensor-corrupt:5", "sensor-ids      FAIL   slot 5 imx219 at cam-i2c/cam-mux.ch5@0x10: imx219 at 0x10: chip id 0xfde6, expected 0x0219"},
        {"mux-stuck:cam-mux", "bus-scan        FAIL   cam-i2c: probe of 0x03: cam-i2c: SDA held low"},
        {"hw-set:camrx2.FRAME_COUNT=7", "ro-reset        FAIL   camrx2.FRAME_COUNT is 0x00000007, reset value 0x00000000"},
        {"stuck-low:sysid.SCRATCH:0x10", "scratch         FAIL   sysid.SCRATCH bits 0x00000010 stuck at 0"},
        {"ignore-writes:sysid.IRQ_MASK", "irq             FAIL   frame-sync interrupt: sysid: no event within 200000 us"},
        {"ignore-writes:sysid.FSYNC_CTRL", "frame-counters  FAIL   sysid.FSYNC_COUNT stayed at 0 for 200 ms"},
        {"lut-crc", "lut-crc         FAIL   stitcher computed LUT CRC"},
        // camheadd's faults, played by the same emulated head.
        {"design-mismatch", "ro-reset        FAIL   sysid.DESIGN_ID is 0x50414efe, reset value 0x50414e01"},
    };
    for (const auto& c : cases) {
        auto run = stdoutOf(std::string("--emu-fault ") + c.fault + " selftest");
        INFO(c.fault << "\n" << run.output);
        CHECK(run.status == 1);
        CHECK(run.output.find(c.line) != std::string::npos);
    }
    // The names camhead-diag used before the one registry still work, with one warning line.
    for (const auto& [old, now, line] : {std::tuple{"bus-stuck:cam-mux", "mux-stuck", "bus-scan        FAIL   cam-i2c: probe"},
                                         std::tuple{"lut-corrupt", "lut-crc", "lut-crc         FAIL   stitcher computed"}}) {
        auto quiet = stdoutOf(std::string("--emu-fault ") + old + " selftest");
        CHECK(quiet.status == 1);
        CHECK(quiet.output.find(line) != std::string::npos);
        auto both = onRing8(std::string("--emu-fault ") + old + " selftest");
        const std::string warning = std::string("camhead-diag: warning: --emu-fault ") +
                                    std::string(old).substr(0, std::string(old).find(':')) +
                                    " is deprecated; use " + now + "\n";
        CHECK(contains(both, warning));
        CHECK(both.output.find(warning) == both.output.rfind(warning));
    }
    // Only the faulty check fails.
    auto one = stdoutOf("--emu-fault stuck-low:sysid.SCRATCH:0x10 selftest");
    CHECK(one.output.find("selftest on emu-ring8: 6 passed, 1 failed") != std::string::npos);
}

TEST_CASE("edid decodes a file without a board and the live EDID through the transmitter", "[diag]")
{
    const std::string file = (fs::path(CAMHEAD_DATA_DIR) / "edid" / "dell-p2415q-hdmi2.0.bin").string();
    auto run = diag("edid " + shellQuote(file));
    CHECK(run.status == 0);
    CHECK(contains(run, "manufacturer DEL, product 0xa0c5, serial 810306626 (G3D7F68O0LLB), name \"DELL P2415Q\""));
    CHECK(contains(run, "preferred 3840x2160@60.00 Hz, pixel clock 594.000 MHz"));
    CHECK(contains(run, "    DTD      1    3840x2160@60.00 (4400x2250, 594.000 MHz)"));
    // The emulated monitor of emu-ring8 is that same EDID.
    auto live = nlohmann::json::parse(stdoutOf("--json edid --live").output);
    auto fromFile = nlohmann::json::parse(diag("--json edid " + shellQuote(file) + " 2>/dev/null").output);
    CHECK(live["modes"] == fromFile["modes"]);
    CHECK(live["serial_string"] == "G3D7F68O0LLB");
    // A truncated EDID is refused, naming the file.
    const fs::path cut = fs::temp_directory_path() / ("camhead-diag-cut-" + std::to_string(::getpid()) + ".bin");
    {
        std::ifstream in(file, std::ios::binary);
        std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
        std::ofstream(cut, std::ios::binary).write(bytes.data(), 100);
    }
    auto bad = diag("edid " + shellQuote(cut.string()));
    fs::remove(cut);
    CHECK(bad.status == 1);
    CHECK(contains(bad, cut.string()));
    CHECK(diag("edid").status == 2);
}

#ifdef CAMHEAD_LUT_TOOL
TEST_CASE("lut info reads a LUT file without a board and selftest checks it through the stitcher", "[diag]")
{
    const fs::path file = fs::temp_directory_path() / ("camhead-diag-" + std::to_string(::getpid()) + ".lut");
    const std::string emulator = CAMHEAD_DIAG_EMULATOR;
    const fs::path rig = fs::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json";
    auto built = runCommand((emulator.empty() ? "" : emulator + " ") + shellQuote(CAMHEAD_LUT_TOOL) + " build --rig " +
                            shellQuote(rig.string()) + " --projection equirect --width 64 --height 32 --out " +
                            shellQuote(file.string()));
    REQUIRE(built.status == 0);
    auto info = diag("lut info " + shellQuote(file.string()));
    CHECK(info.status == 0);
    CHECK(contains(info, ": 64x32, K=2, blend gaussian"));
    CHECK(contains(info, "8 cameras (CRCs verified)"));
    auto selftest = stdoutOf("selftest --lut " + shellQuote(file.string()));
    CHECK(selftest.status == 0);
    CHECK(selftest.output.find("lut-crc         PASS   " + file.string() + ": stitcher CRC") != std::string::npos);
    // One flipped entry byte: the file's own CRC check refuses it.
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(-1, std::ios::end);
        const char last = char(f.get());
        f.seekp(-1, std::ios::end);
        f.put(char(last ^ 1));
    }
    auto corrupt = diag("lut info " + shellQuote(file.string()));
    // selftest refuses a --lut it cannot use before it touches the head: a usage error, no checks run.
    auto refused = onRing8("selftest --lut " + shellQuote(file.string()));
    fs::remove(file);
    CHECK(corrupt.status == 1);
    CHECK(contains(corrupt, "CRC"));
    CHECK(refused.status == 2);
    CHECK(contains(refused, "camhead-diag selftest: --lut "));
    CHECK_FALSE(contains(refused, "ro-reset"));
    auto missing = onRing8("selftest --lut " + shellQuote(file.string()));
    CHECK(missing.status == 2);
    CHECK(contains(missing, "cannot open"));
}
#endif

#ifdef CAMHEAD_DAEMON
namespace {

// camheadd streaming small panoramas with its control socket until stopped.
class Daemon {
public:
    explicit Daemon(const std::string& socket) : socket_(socket)
    {
        log_ = fs::temp_directory_path() / ("camhead-diag-daemon-" + std::to_string(::getpid()) + ".log");
        pid_ = ::fork();
        if (pid_ == 0) {
            const std::string out = log_.string();
            std::freopen(out.c_str(), "w", stdout);
            std::freopen(out.c_str(), "a", stderr);
            ::execl(CAMHEAD_DAEMON, CAMHEAD_DAEMON, "--board", "emu-ring8", "--control", socket.c_str(),
                    "--frames", "inf", "--size", "64x32", "--no-noise", "--no-lut-cache",
                    "--control-allow-write", static_cast<char*>(nullptr));
            std::_Exit(127);
        }
    }
    ~Daemon()
    {
        stop();
        fs::remove(log_);
    }
    // SIGTERM and wait: the daemon stops cleanly (exit 4) and flushes its log.
    int stop()
    {
        int status = 0;
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            ::waitpid(pid_, &status, 0);
            pid_ = -1;
        }
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    // Until the socket answers (the daemon is streaming) or about 60 s passed.
    bool ready() const
    {
        for (int i = 0; i < 600; ++i) {
            if (fs::exists(socket_) && diag("--attach " + shellQuote(socket_) + " status").status == 0)
                return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return false;
    }
    std::string log() const
    {
        std::ifstream in(log_);
        std::stringstream text;
        text << in.rdbuf();
        return text.str();
    }

private:
    std::string socket_;
    fs::path log_;
    pid_t pid_ = -1;
};

} // namespace

// The daemon answers between frames (about a second each on the emulated head),
// so this test keeps to a few requests.
TEST_CASE("--attach reads and writes registers through a running camheadd", "[diag][daemon]")
{
    const std::string socket = (fs::temp_directory_path() / ("camhead-diag-" + std::to_string(::getpid()) + ".sock")).string();
    Daemon daemon(socket);
    REQUIRE(daemon.ready());
    // Generous: under ASan on a loaded machine one emulated frame can take seconds.
    const std::string attach = "--attach " + shellQuote(socket) + " --timeout-ms 120000 ";
    CHECK(diag(attach + "regs read sysid.MAGIC").output == "0x43414d48\n");
    auto write = diag(attach + "regs write sysid.SCRATCH 0x5a5a -y");
    CHECK(write.status == 0);
    CHECK(contains(write, "0x00005a5a\n"));
    CHECK(contains(write, "via " + socket));
    auto refused = diag(attach + "regs write sysid.MAGIC 1 -y");
    CHECK(refused.status == 1);
    CHECK(contains(refused, "read-only"));
    auto status = diag(attach + "--json status");
    CHECK(status.status == 0);
    auto json = nlohmann::json::parse(status.output);
    CHECK(json["board"] == "emu-ring8");
    CHECK(json["cameras"].size() == 8);
    // The text rounds what JSON keeps whole: 10 ms is 529 lines of 18.9 us, 9999.956140350878 us.
    CHECK(json["cameras"][0]["exposure_us"].get<double>() == Approx(9999.956140350878));
    auto human = diag(attach + "status");
    CHECK(contains(human, "  slot 0 up      exposure 9999.96 us gain 1.000\n"));
    auto stats = diag(attach + "stream stats");
    CHECK(stats.status == 0);
    CHECK(nlohmann::json::parse(stats.output).is_object());
    auto badTimeout = diag("--attach " + shellQuote(socket) + " --timeout-ms 0 status");
    CHECK(badTimeout.status == 2);
    CHECK(contains(badTimeout, "--timeout-ms '0' is not 1..600000 ms"));
    auto noTarget = diag("--board emu-ring8 --timeout-ms 100 fpga info");
    CHECK(noTarget.status == 2);
    CHECK(contains(noTarget, "--timeout-ms needs --usb or --attach"));
    CHECK(daemon.stop() == 4);
    INFO(daemon.log());
    CHECK(daemon.log().find("control: wrote 0x00005a5a to sysid.SCRATCH") != std::string::npos);
}
#endif

TEST_CASE("budget: DDR traffic and DMA memory from the board file, exit 1 when the mode does not fit", "[diag]")
{
    // Eight RGB48 rings at 30 fps are more than the ZedBoard's DDR3 moves; the ZCU104's DDR4 fits.
    auto zed = diag("--board zed-ring8 --json budget");
    CHECK(zed.status == 1);
    auto doc = nlohmann::json::parse(zed.output.substr(zed.output.find('{')));
    CHECK(doc["fits"] == false);
    CHECK(doc["ddr"]["name"] == "ddr3-1066-x32");
    CHECK(doc["max_fps"].get<double>() > 1);
    CHECK(doc["max_fps"].get<double>() < 30);
    CHECK(doc["panorama"]["k"] == 2);
    auto zcu = diag("--board zcu104-ring8 budget --size 1024x512 --k 1 --display none");
    CHECK(zcu.status == 0);
    CHECK(contains(zcu, "fits; up to"));
    CHECK(contains(zcu, "u-dma-buf pool"));
    CHECK_FALSE(contains(zcu, "scan-out reads"));
    // Refusals are usage errors, before anything is opened.
    CHECK(diag("budget").status == 2);
    CHECK(diag("--board zed-ring8 budget --k 0").status == 2);
    CHECK(diag("--board zed-ring8 budget --size 100").status == 2);
    CHECK(diag("--board zed-ring8 budget --display 640x480@0").status == 2);
    // Decimal only: "0x10" is not read as 16 on either side, nor blanks taken.
    for (const char* bad : {"--size 16x0x10", "--size 0x10", "--k 0x2", "--fps 0x10", "--fps ' 30'",
                            "--display 1920x1080@0x3c", "--ddr ''", "--ring-bytes 0x2"})
        CHECK(diag(std::string("--board zed-ring8 budget ") + bad).status == 2);
    // --lut FILE that is missing or not a LUT: usage errors.
    CHECK(diag("--board zed-ring8 budget --lut /nonexistent.lut").status == 2);
    CHECK(diag("--board zed-ring8 budget --lut /dev/zero").status == 2); // refused, not read
    CHECK(diag("--board zed-ring8 budget --lut " + std::string(CAMHEAD_SOURCE_DIR) + "/README.md").status == 2);
    auto unknown = diag("--board zed-ring8 budget --ddr lpddr5");
    CHECK(unknown.status == 2);
    CHECK(contains(unknown, "unknown DDR \"lpddr5\""));
}
