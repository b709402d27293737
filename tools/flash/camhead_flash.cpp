// camhead-flash: build, sign, verify and install firmware bundles into A/B slots, with rollback.
#include "camhead/board/board.hpp"
#include "camhead/update/bundle.hpp"
#include "camhead/update/install_steps.hpp"
#include "camhead/update/slot_store.hpp"
#ifdef CAMHEAD_FLASH_USB
#include "camhead/usb/host_client.hpp"
#include "camhead/usb/libusb_transport.hpp"
#endif
#include "camhead/usb/device_service.hpp"
#include "camhead/usb/functionfs_device.hpp"

#include <atomic>
#include <csignal>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace {

using namespace camhead;
using namespace camhead::update;

constexpr const char* usage = R"(usage:
  camhead-flash keygen --secret FILE --public FILE
  camhead-flash build --board B --version V --key SECRET --out X.bundle [--bsp-dir DIR]
                      [--bin F]... [--bitstream F] [--overlay F] [--unit F] [--rig F]
                      [--lut F]... [--config F]...
  camhead-flash verify X.bundle --pubkey P [--board B]
  camhead-flash install X.bundle --pubkey P --root DIR [--board B] [--allow-downgrade]
                      [--bootlimit N]
  camhead-flash boot-attempt --root DIR [--boot-id ID]
  camhead-flash confirm --root DIR
  camhead-flash status --root DIR [--pubkey P]
  camhead-flash push X.bundle --usb [VID:PID|SERIAL] [--pubkey P] [--block-size N]
                      [--timeout-ms MS]
  camhead-flash serve-usb --ffs DIR --root DIR --pubkey P [--board B] [--serial S]
)";

// --name value options (repeatable), flags and positional arguments.
struct Args {
    std::string command;
    std::vector<std::string> positional;
    std::multimap<std::string, std::string> options;
    std::vector<std::string> flags;

    std::string get(const std::string& name) const
    {
        auto it = options.find(name);
        return it == options.end() ? std::string() : it->second;
    }
    std::vector<std::string> all(const std::string& name) const
    {
        std::vector<std::string> out;
        auto [from, to] = options.equal_range(name);
        for (auto it = from; it != to; ++it)
            out.push_back(it->second);
        return out;
    }
    bool flag(const std::string& name) const
    {
        return std::find(flags.begin(), flags.end(), name) != flags.end();
    }
};

int error(const std::string& message)
{
    std::fprintf(stderr, "camhead-flash: error: %s\n", message.c_str());
    return 1;
}

int usageError(const std::string& message)
{
    std::fprintf(stderr, "camhead-flash: %s\n%s", message.c_str(), usage);
    return 2;
}

Result<Args> parse(int argc, char** argv)
{
    static const std::vector<std::string> valued = {
        "--secret", "--public", "--board", "--version", "--key", "--out", "--bsp-dir", "--bin",
        "--bitstream", "--overlay", "--unit", "--rig", "--lut", "--config", "--pubkey", "--root",
        "--bootlimit", "--boot-id", "--block-size", "--timeout-ms", "--ffs",
        "--serial"};
    static const std::vector<std::string> boolean = {"--allow-downgrade"};
    Args args;
    if (argc < 2)
        return fail(Errc::invalid_argument, "no command");
    args.command = argv[1];
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--usb") {
            // The device is optional: the next argument, unless it is an option or a file
            // (the bundle).
            std::string device;
            if (i + 1 < argc && !std::string(argv[i + 1]).starts_with("--") &&
                !std::filesystem::exists(argv[i + 1]))
                device = argv[++i];
            args.options.emplace(a, device);
        } else if (std::find(valued.begin(), valued.end(), a) != valued.end()) {
            if (i + 1 >= argc)
                return fail(Errc::invalid_argument, a + " needs a value");
            args.options.emplace(a, argv[++i]);
        } else if (std::find(boolean.begin(), boolean.end(), a) != boolean.end()) {
            args.flags.push_back(a);
        } else if (a.starts_with("--")) {
            return fail(Errc::invalid_argument, "unknown option " + a);
        } else {
            args.positional.push_back(a);
        }
    }
    return args;
}

int keygen(const Args& a)
{
    if (a.get("--secret").empty() || a.get("--public").empty())
        return usageError("keygen needs --secret and --public");
    auto key = SigningKey::generate();
    if (!key)
        return error(key.error().message());
    if (auto s = key->save(a.get("--secret"), a.get("--public")); !s)
        return error(s.error().message());
    std::printf("wrote %s (secret, keep it off the board) and %s\n", a.get("--secret").c_str(),
                a.get("--public").c_str());
    return 0;
}

int build(const Args& a)
{
    for (const char* required : {"--board", "--version", "--key", "--out"})
        if (a.get(required).empty())
            return usageError(std::string("build needs ") + required);
    auto version = Version::parse(a.get("--version"));
    if (!version)
        return error(version.error().message());
    const std::filesystem::path bspDir =
        a.get("--bsp-dir").empty() ? board::defaultBspDir() : std::filesystem::path(a.get("--bsp-dir"));
    auto boardFile = board::loadBoard(a.get("--board"), bspDir);
    if (!boardFile)
        return error("unknown board " + a.get("--board") + ": " + boardFile.error().message());
    auto key = SigningKey::load(a.get("--key"));
    if (!key)
        return error(key.error().message());

    // The board file and its rig always travel, so the daemon runs from the slot with
    // --bsp-dir SLOT/bsp.
    std::vector<PayloadSource> sources;
    sources.push_back({"board", boardFile->file, ""});
    if (!boardFile->rig.empty())
        sources.push_back({"rig", boardFile->rig, ""});
    for (const char* kind : {"bin", "bitstream", "overlay", "unit", "rig", "lut", "config"})
        for (const auto& file : a.all(std::string("--") + kind))
            sources.push_back({kind, file, ""});
    auto archive = Bundle::build(boardFile->name, boardFile->design, *version, sources, *key);
    if (!archive)
        return error(archive.error().message());
    std::ofstream out(a.get("--out"), std::ios::binary | std::ios::trunc);
    out.write(archive->data(), static_cast<std::streamsize>(archive->size()));
    out.close();
    if (!out)
        return error("cannot write " + a.get("--out"));
    std::printf("built %s: board %s, version %s, %zu payloads, %zu bytes\n", a.get("--out").c_str(),
                boardFile->name.c_str(), version->toString().c_str(), sources.size(), archive->size());
    return 0;
}

Result<Bundle> openBundle(const Args& a)
{
    if (a.positional.size() != 1)
        return fail(Errc::invalid_argument, "name one bundle file");
    if (a.get("--pubkey").empty())
        return fail(Errc::invalid_argument, "--pubkey is required");
    auto key = VerifyKey::load(a.get("--pubkey"));
    if (!key)
        return fail(key.error());
    return Bundle::open(a.positional[0], *key);
}

int verify(const Args& a)
{
    auto bundle = openBundle(a);
    if (!bundle)
        return error(bundle.error().message());
    const auto& m = bundle->manifest();
    if (!a.get("--board").empty() && a.get("--board") != m.board)
        return error("wrong board: the bundle is for " + m.board + ", not " + a.get("--board"));
    std::printf("%s: good signature; board %s, design %s, version %s\n", a.positional[0].c_str(),
                m.board.c_str(), m.design.c_str(), m.version.toString().c_str());
    for (const auto& p : m.payloads)
        std::printf("  %-10s %10llu  %.16s  %s\n", p.kind.c_str(),
                    static_cast<unsigned long long>(p.size), p.sha256.c_str(), p.path.c_str());
    return 0;
}

int install(const Args& a)
{
    if (a.get("--root").empty())
        return usageError("install needs --root DIR");
    auto bundle = openBundle(a);
    if (!bundle)
        return error(bundle.error().message());
    InstallOptions options;
    options.board = a.get("--board");
    options.allowDowngrade = a.flag("--allow-downgrade");
    if (!a.get("--bootlimit").empty())
        options.bootLimit = static_cast<unsigned>(std::stoul(a.get("--bootlimit")));
    if (const char* freeBytes = std::getenv("CAMHEAD_FLASH_FREE_BYTES"))
        options.freeBytes = std::stoull(freeBytes);
    InstallSteps steps;
    std::string report;
    auto slot = SlotStore(a.get("--root")).install(*bundle, options, steps, report);
    if (!slot)
        return error(slot.error().message());
    std::printf("%s\n", report.c_str());
    return 0;
}

int rootCommand(const Args& a)
{
    if (a.get("--root").empty())
        return usageError(a.command + " needs --root DIR");
    SlotStore store(a.get("--root"));
    InstallSteps steps;
    Result<std::string> result = fail(Errc::invalid_argument, "");
    if (a.command == "boot-attempt") {
        // One count per kernel boot, so a daemon restart is not a boot attempt.
        std::string bootId = a.get("--boot-id");
        if (bootId.empty()) {
            std::ifstream in("/proc/sys/kernel/random/boot_id");
            std::getline(in, bootId);
        }
        result = store.bootAttempt(bootId, steps);
    } else if (a.command == "confirm") {
        result = store.confirm(steps);
    } else {
        std::optional<VerifyKey> key;
        if (!a.get("--pubkey").empty()) {
            auto loaded = VerifyKey::load(a.get("--pubkey"));
            if (!loaded)
                return error(loaded.error().message());
            key = *loaded;
        }
        result = store.status(key ? &*key : nullptr);
    }
    if (!result)
        return error(result.error().message());
    std::printf("%s%s", result->c_str(), result->ends_with('\n') ? "" : "\n");
    return 0;
}

// Sends a bundle to a head in update mode over USB (firmware/usb/PROTOCOL.md).
int push(const Args& a)
{
    if (a.positional.size() != 1)
        return usageError("push takes one bundle file");
    if (a.options.find("--usb") == a.options.end())
        return usageError("push needs --usb [VID:PID|SERIAL]");
    std::ifstream in(a.positional[0], std::ios::binary);
    if (!in)
        return error("bundle " + a.positional[0] + ": cannot open");
    const std::string bundle((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!a.get("--pubkey").empty()) {
        // Optional local check first; the head verifies the bundle again before installing.
        auto key = VerifyKey::load(a.get("--pubkey"));
        if (!key)
            return error(key.error().message());
        auto opened = Bundle::fromArchive(bundle, a.positional[0], *key);
        if (!opened)
            return error(opened.error().message());
    }
#ifdef CAMHEAD_FLASH_USB
    auto match = usb::DeviceMatch::parse(a.get("--usb"));
    if (!match)
        return usageError(match.error().message());
    usb::PushOptions options;
    unsigned timeoutMs = 5000;
    try {
        if (!a.get("--block-size").empty())
            options.blockSize = static_cast<std::uint32_t>(std::stoul(a.get("--block-size")));
        if (!a.get("--timeout-ms").empty())
            timeoutMs = static_cast<unsigned>(std::stoul(a.get("--timeout-ms")));
    } catch (const std::exception&) {
        return usageError("--block-size and --timeout-ms take a number");
    }
    auto transport = usb::LibusbTransport::open(*match, timeoutMs);
    if (!transport)
        return error(transport.error().message());
    usb::HostClient client(**transport);
    int lastTenth = -1;
    options.progress = [&](std::uint32_t done, std::uint32_t total) {
        const int tenth = static_cast<int>(10ull * done / total);
        if (tenth != lastTenth)
            std::fprintf(stderr, "camhead-flash: %u/%u blocks\n", done, total);
        lastTenth = tenth;
    };
    auto report = client.push(bundle, options);
    if (!report) {
        const bool resumable = report.error().code() == Errc::device_gone || report.error().code() == Errc::timeout;
        return error(report.error().message() +
                     (resumable ? "; the head keeps what it received: push the same bundle again to resume" : ""));
    }
    std::printf("pushed %s to %s: %u blocks%s%s\n%s\n", a.positional[0].c_str(), (*transport)->describe().c_str(),
                report->blocks,
                report->resumedAt ? (", resumed at block " + std::to_string(report->resumedAt)).c_str() : "",
                report->resent ? (", " + std::to_string(report->resent) + " resent").c_str() : "",
                report->installReport.c_str());
    return 0;
#else
    return error("this camhead-flash was built without libusb-1.0 (libusb-1.0-0-dev): push --usb is unavailable");
#endif
}

std::atomic<bool> stopServing{false};

extern "C" void onStopSignal(int) { stopServing = true; }

// The head's side of push: the camhead USB interface in update mode on a FunctionFS
// mount (the gadget is set up in configfs; bind the UDC once this has written its
// descriptors). Serves status and DFU; registers are camheadd's.
int serveUsb(const Args& a)
{
    for (const char* required : {"--ffs", "--root", "--pubkey"})
        if (a.get(required).empty())
            return usageError(std::string("serve-usb needs ") + required);
    auto key = VerifyKey::load(a.get("--pubkey"));
    if (!key)
        return error(key.error().message());
    SlotStore store(a.get("--root"));
    UbootEnv env(std::filesystem::path(a.get("--root")) / "boot" / "uboot.env",
                 std::filesystem::path(a.get("--root")) / "boot" / "uboot-redund.env");
    SlotState active;
    if (env.exists() && env.load())
        active = store.inspect(env.get("camhead_slot"), nullptr);
    const std::string boardName = a.get("--board").empty() ? active.board : a.get("--board");
    if (boardName.empty())
        return usageError("serve-usb: no installed slot under " + a.get("--root") + " names the board: pass --board");
    auto boardFile = board::loadBoard(boardName, board::defaultBspDir());
    const std::string designName = boardFile ? boardFile->design : "panohead";
    const regs::Design* design = regs::findDesign(designName);
    if (!design)
        return error("board " + boardName + ": design " + designName + " is not in this build");
    usb::DfuConfig config{a.get("--root"), *key, boardName, false, 3, std::nullopt, 512u << 20};
    usb::DfuTarget dfu(config);
    usb::DeviceService service(
        *design,
        [](const std::string& instance) -> Result<hal::MmioWindow*> {
            return fail(Errc::unsupported, "camhead-flash serve-usb serves no registers (" + instance +
                                               "): camheadd does");
        },
        usb::DeviceIdentity{boardName, active.committed ? active.version : "none", a.get("--serial")}, &dfu);
    auto device = usb::FunctionFsDevice::open(a.get("--ffs"), service);
    if (!device)
        return error(device.error().message());
    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
    std::fprintf(stderr, "camhead-flash: serving board %s (installed %s) on %s; bind the UDC now\n",
                 boardName.c_str(), active.committed ? active.version.c_str() : "nothing",
                 a.get("--ffs").c_str());
    if (auto s = (*device)->run(stopServing); !s)
        return error(s.error().message());
    std::printf("camhead-flash: serve-usb stopped; DFU state %s\n",
                std::string(usb::dfuStateName(static_cast<std::uint8_t>(dfu.state()))).c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    auto args = parse(argc, argv);
    if (!args)
        return usageError(args.error().message());
    const std::string& c = args->command;
    if (c == "keygen")
        return keygen(*args);
    if (c == "build")
        return build(*args);
    if (c == "verify")
        return verify(*args);
    if (c == "install")
        return install(*args);
    if (c == "boot-attempt" || c == "confirm" || c == "status")
        return rootCommand(*args);
    if (c == "push")
        return push(*args);
    if (c == "serve-usb")
        return serveUsb(*args);
    if (c == "--help" || c == "-h" || c == "help") {
        std::printf("%s", usage);
        return 0;
    }
    return usageError("unknown command \"" + c + "\"");
}
