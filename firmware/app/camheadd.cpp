// camheadd: the camera-head daemon. Today: load the board, bring the head up, print its inventory.
#include "camhead/board/board.hpp"
#include "camhead/drivers/sysid.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/platform/emu_head.hpp"

#include <cstdio>
#include <cstring>
#include <string>

using namespace camhead;

namespace {

struct Options {
    std::string board;
    std::string bspDir;
};

void usage(FILE* out)
{
    std::fprintf(out,
                 "usage: camheadd --board NAME|PATH [--bsp-dir DIR]\n"
                 "  Loads the board, opens its platform (Linux devices, or the emulated head\n"
                 "  for emu-* boards), checks the PL design identity, powers and probes every\n"
                 "  sensor, and prints the inventory of windows, buses and devices.\n");
}

bool parse(int argc, char** argv, Options& options)
{
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&](const char* flag) -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "camheadd: %s needs a value\n", flag);
                return nullptr;
            }
            return argv[++i];
        };
        if (arg == "--help" || arg == "-h") {
            usage(stdout);
            std::exit(0);
        } else if (arg == "--board") {
            const char* v = value("--board");
            if (!v)
                return false;
            options.board = v;
        } else if (arg == "--bsp-dir") {
            const char* v = value("--bsp-dir");
            if (!v)
                return false;
            options.bspDir = v;
        } else {
            std::fprintf(stderr, "camheadd: unknown argument '%s'\n", arg.c_str());
            return false;
        }
    }
    if (options.board.empty()) {
        std::fprintf(stderr, "camheadd: --board is required\n");
        return false;
    }
    return true;
}

double millis(hal::Nanos t) { return static_cast<double>(t.count()) / 1e6; }

void printWindows(platform::Platform& platform)
{
    std::printf("\nIP windows of design %s:\n", std::string(platform.design().name).c_str());
    std::printf("  %-9s %-10s %-8s %-4s %s\n", "instance", "base", "size", "irq", "core");
    for (const auto& instance : platform.design().instances) {
        const std::string irq = instance.irq >= 0 ? std::to_string(instance.irq) : "-";
        std::printf("  %-9s 0x%08llx %-8s %-4s %s (%zu registers)\n",
                    std::string(instance.name).c_str(),
                    static_cast<unsigned long long>(instance.base),
                    (std::to_string(instance.size / 1024) + " KiB").c_str(), irq.c_str(),
                    std::string(instance.ip->name).c_str(), instance.ip->registers.size());
    }
}

void printEmulatedBuses(platform::EmuHead& head)
{
    for (const auto& desc : head.board().i2cBuses) {
        auto* bus = head.emuI2c(desc.name);
        std::printf("\nI2C bus %s (emulated, %u kHz): %llu transfers, %llu bits, %.3f ms busy\n",
                    desc.name.c_str(), desc.clockHz / 1000,
                    static_cast<unsigned long long>(bus->transferCount()),
                    static_cast<unsigned long long>(bus->bitCount()), millis(bus->busyTime()));
        std::vector<hal::emu::I2cSegment::Entry> devices;
        bus->root().listDevices(devices);
        for (const auto& device : devices)
            std::printf("  %-16s 0x%02x  %s\n", device.segment.c_str(), device.address,
                        device.model.c_str());
    }
    std::printf("\nGPIO lines:\n");
    for (const auto& line : head.gpioSim().lines())
        std::printf("  %-10s %-16s %s%s\n", line.chip.c_str(), line.line.c_str(),
                    line.level ? "high" : "low",
                    line.requested ? (" (" + line.consumer + ")").c_str() : "");
}

} // namespace

int main(int argc, char** argv)
{
    Options options;
    if (!parse(argc, argv, options)) {
        usage(stderr);
        return 2;
    }
    const auto bspDir = options.bspDir.empty() ? board::defaultBspDir()
                                               : std::filesystem::path(options.bspDir);
    auto loaded = board::loadBoard(options.board, bspDir);
    if (!loaded) {
        std::fprintf(stderr, "camheadd: %s\n", loaded.error().describe().c_str());
        return 1;
    }
    const board::Board& desc = *loaded;
    std::printf("camheadd: board %s (%s), design %s\n  %s\n", desc.name.c_str(),
                desc.emulated ? "emulated" : "hardware", desc.design.c_str(),
                desc.description.c_str());

    auto platform = platform::openPlatform(desc);
    if (!platform) {
        std::fprintf(stderr, "camheadd: %s\n", platform.error().describe().c_str());
        return 1;
    }
    auto report = pipeline::bringUp(**platform);
    if (!report) {
        std::fprintf(stderr, "camheadd: bring-up refused: %s\n",
                     report.error().describe().c_str());
        return 1;
    }
    const auto& id = report->identity;
    std::printf("camheadd: PL design id 0x%08x version %s, %u cameras, K=%u: matches the board\n",
                id.designId, id.versionString().c_str(), id.cameras(), id.maxContributions());

    printWindows(**platform);
    std::printf("\nSensors:\n");
    for (const auto& s : report->sensors) {
        if (s.error)
            std::printf("  slot %d %-8s %-26s DOWN: %s\n", s.slot, s.part.c_str(), s.where.c_str(),
                        s.error->describe().c_str());
        else
            std::printf("  slot %d %-8s %-26s chip id 0x%04x\n", s.slot, s.part.c_str(),
                        s.where.c_str(), *s.chipId);
    }
    if (auto* head = dynamic_cast<platform::EmuHead*>(platform->get()))
        printEmulatedBuses(*head);
    std::printf("\ncamheadd: bring-up done: %zu of %zu sensors up in %.3f ms (%s time)\n",
                report->sensorsUp(), report->sensors.size(), millis(report->elapsed),
                (*platform)->emulated() ? "virtual" : "wall");
    return report->sensorsUp() == report->sensors.size() ? 0 : 3;
}
