// camhead-diag: register-level diagnostics of a camera head, directly on its HAL or through camheadd.
#include "diag.hpp"

#include "camhead/version.hpp"

#ifdef CAMHEAD_DIAG_USB
#include "camhead/usb/libusb_transport.hpp"
#include "usb_cmd.hpp"
#endif

#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

namespace camhead::diag {

namespace {

const char* const mainHelp =
    "usage: camhead-diag [--board NAME|PATH [--bsp-dir DIR] [--bringup] [--emu-fault F]...\n"
    "                    | --attach SOCKET | --usb [VID:PID|SERIAL]] [--timeout-ms MS]\n"
    "                    [--json] [-y] [--force] COMMAND ...\n"
    "  --board      a board from the bsp folder (or a board.json path): an emulated board gets an\n"
    "               in-process emulated head (powered, reset state), a real one its UIO//dev/mem\n"
    "               windows, i2c-dev, spidev and GPIO lines\n"
    "  --bringup    run the normal bring-up first (design check, sensors powered and probed)\n"
    "  --attach     talk to a running camheadd over its control socket (camheadd --control PATH),\n"
    "               so diagnostics never race the daemon (regs, mem, stream stats, status); it\n"
    "               answers between frames, --timeout-ms (default 5000) is how long to wait\n"
    "  --usb        talk to a head over its USB control interface (libusb-1.0), matched by hex\n"
    "               VID:PID or serial: status, regs read|write, fpga info (camhead-diag --usb --help)\n"
    "  --emu-fault  emulated boards only: inject a fault F (the list below; camheadd --inject\n"
    "               takes the same)\n"
    "  --json       one JSON document on stdout instead of text; a failure adds \"ok\": false,\n"
    "               \"exit\" and \"error\" to it, or is {\"ok\":false,\"error\":\"...\",\"exit\":N}\n"
    "  -y           do not ask before writing (asked only when stdin is a terminal)\n"
    "  --force      mem: allow addresses outside the board's declared windows\n"
    "commands: regs mem i2c spi gpio sensor fpga sysmon lut stream status selftest edid budget\n"
    "  camhead-diag COMMAND --help   explains one command; camhead-diag --version\n"
    "Every write is logged on stderr. Exit codes: 0 ok, 1 a check failed or the device refused,\n"
    "2 usage error.\n";

// The main help with the fault list of the registry (CAM: a sensor slot, FRAME: counts from 1).
std::string mainHelpText()
{
    return std::string(mainHelp) + "Faults (--emu-fault; CAM is a sensor slot, FRAME counts from 1):\n" +
           platform::faultHelp();
}

const char* const usbHelp =
    "usage: camhead-diag --usb [VID:PID|SERIAL] [--timeout-ms MS] [--json] COMMAND\n"
    "       COMMAND: status | regs read IP.REG[.FIELD] | regs write IP.REG[.FIELD] VALUE [-y]\n"
    "                | fpga info\n"
    "  Talks to a head's camhead USB interface (class ff/43/01) with libusb-1.0; the device is\n"
    "  matched by hex VID:PID or serial number (none: the only head attached). Requests time out\n"
    "  after MS (default 2000). status: the head's INFO and STATUS as key=value lines. regs: the\n"
    "  head resolves the name and refuses as camhead-diag does (read-only, write-only); a write\n"
    "  unlocks the head first, is confirmed and logged like every write, prints the read-back\n"
    "  and locks again; enum names are resolved here from the design the head reports. fpga\n"
    "  info: the sysid block read over USB against the design the head reports.\n"
    "  Exit codes: 0 ok, 1 refused / not found / unplugged / timed out / stalled, 2 usage.\n";

const std::map<std::string, const char*> helps = {
    {"regs",
     "usage: camhead-diag regs list [IP]\n"
     "       camhead-diag regs read IP.REG[.FIELD]\n"
     "       camhead-diag regs write IP.REG[.FIELD] VALUE [-y]\n"
     "       camhead-diag regs dump IP [--all]\n"
     "       camhead-diag regs watch IP.REG[.FIELD] [--count N] [--interval MS]\n"
     "  list: IP.REG OFFSET ACCESS RESET DESCRIPTION, ACCESS one of rw ro wo rc w1c.\n"
     "  read: a register as 0x%08x, a field as its value and enum name.\n"
     "  write: VALUE is a number or an enum name of the field; read-only registers and fields\n"
     "  are refused; a field of a w1c register is written alone (1 clears it), other fields by\n"
     "  read-modify-write; prints the read-back and fails when rw bits did not take.\n"
     "  dump: every register of an instance decoded into fields (read-clear ones only with --all).\n"
     "  watch: samples every MS (default 1000, virtual time on emulated boards), N times (0: forever).\n"},
    {"mem",
     "usage: camhead-diag mem read ADDR [b|h|w]\n"
     "       camhead-diag mem write ADDR [b|h|w] VALUE [-y]\n"
     "       camhead-diag mem dump ADDR [b|h|w] LEN\n"
     "  Raw bus addresses (devmem2-like), confined to the design's IP windows and the board's DDR\n"
     "  window unless --force (real boards: /dev/mem). IP windows take 32-bit writes only. A range\n"
     "  that starts in a window and leaves it, or wraps past 2^64, is refused (exit 2).\n"},
    {"i2c",
     "usage: camhead-diag i2c detect BUS [--mux CH]\n"
     "       camhead-diag i2c get BUS ADDR [REG] [--reg16] [--mux CH]\n"
     "       camhead-diag i2c set BUS ADDR REG VALUE [--reg16] [--mux CH] [-y]\n"
     "       camhead-diag i2c dump BUS ADDR [START] [--reg16] [--mux CH]\n"
     "  BUS is a board bus name; --mux CH (or SWITCH:CH) selects a channel of the bus's PCA9548\n"
     "  switch through its driver (its reset line is released for the command). detect prints\n"
     "  the i2cdetect grid of 0x03..0x77 (the bus's switches released from reset, so they show),\n"
     "  dump the i2cdump table of 256 registers from START.\n"
     "  --reg16: 16-bit register addresses (sensors).\n"},
    {"spi", "usage: camhead-diag spi xfer DEV HEXBYTES... [-y]\n"
            "  One full-duplex transfer on a board SPI device; prints the bytes clocked in.\n"},
    {"gpio", "usage: camhead-diag gpio list | get NAME | set NAME 0|1 [-y]\n"
             "  Lines by their board names; values are logical (1 = active, also for active-low\n"
             "  lines). A set holds the line only while camhead-diag runs (like gpioset).\n"},
    {"sensor",
     "usage: camhead-diag sensor list\n"
     "       camhead-diag sensor info CAM\n"
     "       camhead-diag sensor get CAM REG [--bytes N]\n"
     "       camhead-diag sensor set CAM REG VALUE [--bytes N] [-y]\n"
     "       camhead-diag sensor regs CAM\n"
     "       camhead-diag sensor exposure CAM [US] [-y]\n"
     "  CAM is a camera slot; its bus, switch channel and address come from the board file.\n"
     "  REG is a register name of the part's map (hal/chips/<part>.json: CHIP_ID, Exp_time, any\n"
     "  case; the register's width) or an address (--bytes, default one register word). regs\n"
     "  prints every readable register of the map with its fields and, where it differs, its\n"
     "  reset value. IMX219 on I2C and CMV12000 on SPI; info and exposure are IMX219 only.\n"
     "  Sensors answer only when powered: use --bringup (without it list says \"powered off\").\n"
     "  list exits 1 unless every sensor answers (IMX219: its chip id; CMV12000: Training_pattern\n"
     "  at its power-on value).\n"},
    {"fpga", "usage: camhead-diag fpga info\n"
             "  The design identity block: magic, design id and name, version, build time,\n"
             "  capabilities, and whether it is the board's design.\n"},
    {"sysmon", "usage: camhead-diag sysmon\n"
               "  Temperature and supplies of the system monitor, with alarms and thresholds.\n"},
    {"lut", "usage: camhead-diag lut info FILE\n"
            "       camhead-diag lut verify [FILE]\n"
            "  info: a LUT file's header (fully verified). verify: the LUT the stitcher points at\n"
            "  (LUT_ADDR/LUT_SIZE; emulated DDR, or /dev/mem on a board) is read back and its CRC\n"
            "  checked against LUT_CRC_EXPECTED (and against FILE when given).\n"},
    {"stream", "usage: camhead-diag stream stats\n"
               "  Frame counters and errors of the receivers, frame sync and stitcher (with --attach:\n"
               "  the daemon's stats).\n"},
    {"status", "usage: camhead-diag --attach SOCKET status\n"
               "  The daemon's state, board, frame and cameras (exposure in us to 2 decimals, gain to\n"
               "  3; --json: as the daemon reports them).\n"},
    {"edid", "usage: camhead-diag edid FILE | --live\n"
             "  Decodes an EDID (camhead_edid): manufacturer, product, serial, preferred timing as\n"
             "  WxH@Hz with pixel clock, and every mode. --live powers the board's HDMI transmitter\n"
             "  and reads the monitor's EDID over DDC (with --board); a FILE needs no board.\n"},
    {"budget",
     "usage: camhead-diag --board NAME budget [--size WxH] [--k K] [--fps F] [--display WxH[@HZ]|none]\n"
     "                                        [--ddr PRESET] [--ddr-efficiency E] [--ring-bytes B] [--lut FILE]\n"
     "  The DDR traffic of every DMA master (sensor writes, the stitcher's LUT, source and\n"
     "  framebuffer traffic, HDMI composition, scan-out) in GB/s and MB per frame, against the\n"
     "  board's DDR (memory.ddr, or --ddr: ddr3-1066-x32, ddr4-2400-x64) at E of its peak\n"
     "  (default 0.7), the frame rate that fits, and the DMA memory of the mode (frame rings,\n"
     "  LUTs, framebuffers) with the u-dma-buf pool it needs. Defaults: 2048x1024, K=2, the\n"
     "  sensors' frame rate, a 1920x1080@60 display. Reads the board file only; exit 1 when\n"
     "  the mode does not fit the DDR. --ring-bytes B: what if the receivers stored B bytes a\n"
     "  pixel (2: RAW16 Bayer, demosaic in the stitcher) instead of RGB48's 6. --lut FILE: the\n"
     "  LUT's size, K and file bytes (camhead-lut build; a v2 mesh LUT is a what-if: the\n"
     "  stitcher reads the v1 records the firmware decodes it into).\n"},
    {"selftest",
     "usage: camhead-diag selftest [--lut FILE]\n"
     "  Scratch walking ones/zeros, read-only registers at their reset values, bus scan against\n"
     "  the board file, sensor chip ids, LUT CRC (a test LUT, or FILE, through the stitcher),\n"
     "  frame counters advancing and IRQ delivery. Runs bring-up itself. A PASS/FAIL table or\n"
     "  JSON; exit 1 when any check fails.\n"},
};

// Options a command may take with a value, and flags.
const std::set<std::string> valueOptions = {"--mux",  "--count", "--interval", "--bytes",
                                            "--lut",  "--size",  "--k",        "--fps",
                                            "--display", "--ddr", "--ddr-efficiency", "--ring-bytes"};
const std::set<std::string> flagOptions = {"--reg16", "--all", "--live"};
// Which command takes which of them: any other is a usage error naming the command (an option a
// command silently ignored would look like it had done something).
const std::map<std::string, std::set<std::string>> commandOptions = {
    {"i2c", {"--mux", "--reg16"}},
    {"sensor", {"--bytes"}},
    {"regs", {"--count", "--interval", "--all"}},
    {"selftest", {"--lut"}},
    {"edid", {"--live"}},
    {"budget", {"--size", "--k", "--fps", "--display", "--ddr", "--ddr-efficiency", "--ring-bytes", "--lut"}},
};

using Handler = std::function<int(Session&, const Args&)>;
const std::map<std::string, Handler> commands = {
    {"regs", cmdRegs},     {"mem", cmdMem},       {"i2c", cmdI2c},       {"spi", cmdSpi},
    {"gpio", cmdGpio},     {"sensor", cmdSensor}, {"fpga", cmdFpga},     {"sysmon", cmdSysmon},
    {"lut", cmdLut},       {"stream", cmdStream}, {"status", cmdStatus}, {"selftest", cmdSelftest},
    {"edid", cmdEdid},
};

// Commands that need a board's HAL (the daemon owns buses and lines).
const std::set<std::string> directOnly = {"i2c", "spi", "gpio", "sensor", "sysmon", "selftest"};

// The commands --usb knows; any other word after --usb is the device to match.
const std::set<std::string> usbCommands = {"status", "regs", "fpga"};

// A usage error of the command line as a whole: one line (and the main help) on stderr.
int mainUsage(const std::string& message, bool withHelp = false)
{
    std::fprintf(stderr, "camhead-diag: %s\n%s", message.c_str(), withHelp ? mainHelpText().c_str() : "");
    noteError(message);
    return exitUsage;
}

int runOverUsb(const GlobalOptions& options, const std::string& match, const std::string& timeout,
               const std::string& command, const Args& args)
{
    if (!options.board.empty() || !options.attach.empty() || options.bringup || !options.faults.empty() ||
        !options.bspDir.empty() || options.force || !args.options.empty()) {
        const int code = mainUsage("--usb takes no --board, --attach, --bsp-dir, --bringup, --emu-fault, "
                                   "--force or command options");
        std::fprintf(stderr, "%s", options.json ? "" : usbHelp);
        return code;
    }
    auto timeoutMs = parseNumber(timeout.empty() ? "2000" : timeout, 600000);
    if (!timeoutMs || *timeoutMs == 0)
        return mainUsage("--timeout-ms '" + timeout + "' is not 1..600000 ms");
#ifdef CAMHEAD_DIAG_USB
    auto device = usb::DeviceMatch::parse(match);
    if (!device)
        return usageError("--usb", device.error().message());
    auto link = usb::LibusbTransport::open(*device, static_cast<unsigned>(*timeoutMs));
    if (!link) {
        failWith(link.error());
        return link.error().code() == Errc::invalid_argument ? exitUsage : exitFailed;
    }
    std::vector<std::string> words{command};
    words.insert(words.end(), args.positional.begin(), args.positional.end());
    // With --json the command's document goes through printJson (one document per run).
    std::ostringstream document;
    UsbIo io{options.json ? static_cast<std::ostream&>(document) : std::cout, std::cerr, options.json,
             [&options](const std::string& what) { return confirmOnTerminal(options.yes, what); }};
    const int code = runUsb(**link, words, io);
    std::cout.flush();
    if (!io.error.empty())
        noteError(io.error);
    if (!document.str().empty()) {
        auto parsed = nlohmann::json::parse(document.str(), nullptr, false);
        if (parsed.is_discarded())
            std::fputs(document.str().c_str(), stdout);
        else
            printJson(parsed);
    }
    return code;
#else
    (void)match;
    (void)command;
    return failWith("this camhead-diag was built without libusb-1.0 (libusb-1.0-0-dev): --usb is unavailable");
#endif
}

int run(int argc, char** argv)
{
    GlobalOptions options;
    bool usb = false;
    std::string usbMatch;
    std::string usbTimeout;
    std::string command;
    Args args;
    bool help = false;
    bool version = false;
    // --json anywhere on the line: errors found before it is reached are JSON too.
    for (int i = 1; i < argc; ++i)
        if (std::string_view(argv[i]) == "--json")
            setJsonOutput(true);
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&](std::string& target) {
            if (i + 1 >= argc)
                return false;
            target = argv[++i];
            return true;
        };
        bool okValue = true;
        if (arg == "--help" || arg == "-h") {
            help = true;
        } else if (arg == "--version") {
            version = true;
        } else if (arg == "--board") {
            okValue = value(options.board);
        } else if (arg == "--bsp-dir") {
            okValue = value(options.bspDir);
        } else if (arg == "--attach") {
            okValue = value(options.attach);
        } else if (arg == "--emu-fault") {
            std::string spec;
            okValue = value(spec);
            options.faults.push_back(spec);
        } else if (arg == "--usb") {
            usb = true;
            if (i + 1 < argc && argv[i + 1][0] != '-' && !usbCommands.count(argv[i + 1]))
                usbMatch = argv[++i];
        } else if (arg == "--timeout-ms") {
            okValue = value(usbTimeout);
        } else if (arg == "--json") {
            options.json = true;
        } else if (arg == "--bringup") {
            options.bringup = true;
        } else if (arg == "-y" || arg == "--yes") {
            options.yes = true;
        } else if (arg == "--force") {
            options.force = true;
        } else if (valueOptions.count(arg)) {
            okValue = value(args.options[arg]);
        } else if (flagOptions.count(arg)) {
            args.options[arg] = "";
        } else if (arg.size() > 1 && arg[0] == '-' && !(arg.size() > 1 && std::isdigit(static_cast<unsigned char>(arg[1])))) {
            return mainUsage("unknown option " + arg, !options.json);
        } else if (command.empty()) {
            command = arg;
        } else {
            args.positional.push_back(arg);
        }
        if (!okValue)
            return mainUsage(arg + " needs a value");
    }
    if (version) {
        if (options.json)
            printJson(versionJson("camhead-diag"));
        else
            std::printf("%s", versionText("camhead-diag").c_str());
        return exitOk;
    }
    if (help && usb) {
        std::printf("%s", usbHelp);
        return exitOk;
    }
    if (help) {
        auto it = helps.find(command);
        std::printf("%s", it != helps.end() ? it->second : mainHelpText().c_str());
        return exitOk;
    }
    if (command.empty())
        return mainUsage("missing command", !options.json);
    if (usb)
        return runOverUsb(options, usbMatch, usbTimeout, command, args);
    if (!usbTimeout.empty()) {
        if (options.attach.empty())
            return mainUsage("--timeout-ms needs --usb or --attach");
        const auto ms = parseNumber(usbTimeout, 600000);
        if (!ms || *ms == 0)
            return mainUsage("--timeout-ms '" + usbTimeout + "' is not 1..600000 ms");
        options.attachTimeoutMs = static_cast<unsigned>(*ms);
    }
    for (const auto& [option, value] : args.options) {
        if (command != "budget" && !commands.count(command))
            break; // an unknown command is reported as such below
        const auto allowed = commandOptions.find(command);
        if (allowed == commandOptions.end() || !allowed->second.count(option)) {
            std::string takes;
            if (allowed != commandOptions.end())
                for (const auto& o : allowed->second)
                    takes += (takes.empty() ? "" : ", ") + o;
            return mainUsage(option + " is not an option of '" + command + "' (" +
                             (takes.empty() ? "it takes none" : "it takes " + takes) + ")");
        }
    }
    if (command == "budget")
        return cmdBudget(options, args);
    auto handler = commands.find(command);
    if (handler == commands.end())
        return mainUsage("unknown command '" + command + "'", !options.json);
    if (options.board.empty() && options.attach.empty()) {
        if (command == "edid")
            return cmdEdidFile(options, args);
        if (command == "lut" && !args.positional.empty() && args.positional[0] == "info")
            return cmdLutInfo(options, args);
    }
    if (options.board.empty() == options.attach.empty())
        return mainUsage("give exactly one of --board NAME|PATH, --attach SOCKET or --usb [VID:PID|SERIAL]");
    if (!options.attach.empty() && (options.bringup || !options.faults.empty() || !options.bspDir.empty()))
        return mainUsage("--bringup, --emu-fault and --bsp-dir need --board, not --attach");
    if (!options.attach.empty() && directOnly.count(command))
        return mainUsage(command + " needs --board: with --attach the daemon owns the buses and lines");
    bool configProblem = false;
    auto session = Session::open(options, &configProblem);
    if (!session) {
        failWith(session.error());
        // No such board, a board file that does not parse, a bad --emu-fault spec: usage or
        // configuration errors (2, as camheadd); a platform or device problem is not.
        return configProblem || session.error().code() == Errc::invalid_argument ? exitUsage
                                                                                   : exitFailed;
    }
    return handler->second(**session, args);
}

} // namespace

const char* commandHelp(const std::string& command)
{
    auto it = helps.find(command);
    return it == helps.end() ? "" : it->second;
}

} // namespace camhead::diag

int main(int argc, char** argv) { return camhead::diag::finishRun(camhead::diag::run(argc, argv)); }
