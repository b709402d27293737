// camheadd: the camera-head daemon: bring-up, inventory, streaming panoramas.
#include "camhead/board/board.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/drivers/sysid.hpp"
#include "camhead/image/image.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/pipeline/exposure.hpp"
#include "camhead/pipeline/frame_sink.hpp"
#include "camhead/pipeline/streamer.hpp"
#include "camhead/platform/emu_head.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

using namespace camhead;

namespace {

struct Options {
    std::string board;
    std::string bspDir;
    std::string scene;
    int frames = 0;
    std::vector<std::string> outputs;
    std::string ae = "fixed:10000";
    int snapshotEvery = 0;
    pipeline::StreamConfig stream;
    bool noise = true;
};

void usage(FILE* out)
{
    std::fprintf(out,
                 "usage: camheadd --board NAME|PATH [--bsp-dir DIR] [--scene FILE] [--frames N]\n"
                 "                [--output png:DIR|y4m:PATH|y4m:-]... [--snapshot-every N] [--size WxH]\n"
                 "                [--blend nearest|feather|gaussian]\n"
                 "                [--projection equirect|cpd|cylinder] [--ae fixed:US] [--no-noise]\n"
                 "  Loads the board, opens its platform (Linux devices, or the emulated head\n"
                 "  for emu-* boards, whose sensors view --scene), checks the PL design\n"
                 "  identity, powers and probes every sensor and prints the inventory. With\n"
                 "  --frames N it then streams N panoramas through the stitcher and writes\n"
                 "  the last one (and every --snapshot-every'th) as PNG into DIR.\n"
                 "  Exit codes: 0 ok, 1 refused or failed, 2 usage, 3 some sensors down.\n");
}

bool parseInt(const char* text, int& out)
{
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    if (!*text || *end || v < 0 || v > 1'000'000)
        return false;
    out = int(v);
    return true;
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
        } else if (arg == "--scene") {
            const char* v = value("--scene");
            if (!v)
                return false;
            options.scene = v;
        } else if (arg == "--frames" || arg == "--snapshot-every") {
            const char* v = value(arg.c_str());
            int& target = arg == "--frames" ? options.frames : options.snapshotEvery;
            if (!v || !parseInt(v, target)) {
                std::fprintf(stderr, "camheadd: %s needs a whole number, got '%s'\n", arg.c_str(),
                             v ? v : "");
                return false;
            }
        } else if (arg == "--output") {
            const char* v = value("--output");
            if (!v)
                return false;
            options.outputs.push_back(v);
        } else if (arg == "--size") {
            const char* v = value("--size");
            int w = 0, h = 0;
            char x = 0;
            if (!v || std::sscanf(v, "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 16 || h < 8 ||
                w > 4096 || h > 2048) {
                std::fprintf(stderr, "camheadd: --size takes WxH within 16x8..4096x2048, got '%s'\n",
                             v ? v : "");
                return false;
            }
            options.stream.width = w;
            options.stream.height = h;
        } else if (arg == "--blend") {
            const char* v = value("--blend");
            auto mode = v ? lut::blendModeFromName(v) : std::nullopt;
            if (!mode) {
                std::fprintf(stderr, "camheadd: --blend takes nearest, feather or gaussian\n");
                return false;
            }
            options.stream.blend = *mode;
        } else if (arg == "--projection") {
            const char* v = value("--projection");
            const std::string p = v ? v : "";
            if (p == "equirect")
                options.stream.projection = lut::GridType::equirect;
            else if (p == "cpd")
                options.stream.projection = lut::GridType::cpd;
            else if (p == "cylinder")
                options.stream.projection = lut::GridType::cylinder;
            else {
                std::fprintf(stderr, "camheadd: --projection takes equirect, cpd or cylinder\n");
                return false;
            }
        } else if (arg == "--ae") {
            const char* v = value("--ae");
            if (!v)
                return false;
            auto controller = pipeline::makeExposureController(v);
            if (!controller) {
                std::fprintf(stderr, "camheadd: --ae: %s\n", controller.error().message().c_str());
                return false;
            }
            options.ae = v;
        } else if (arg == "--no-noise") {
            options.noise = false;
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

bool stream(platform::Platform& platform, pipeline::BringupReport& report, const Options& options)
{
    auto rig = calib::loadRig(platform.board().rig, calib::RigFormat::camhead);
    if (!rig) {
        std::fprintf(stderr, "camheadd: rig: %s\n", rig.error().describe().c_str());
        return false;
    }
    pipeline::Streamer streamer(platform, report, std::move(*rig));
    auto controller = pipeline::makeExposureController(options.ae);
    if (!controller) {
        std::fprintf(stderr, "camheadd: --ae: %s\n", controller.error().message().c_str());
        return false;
    }
    streamer.setExposureController(std::move(*controller));
    if (auto s = streamer.start(options.stream); !s) {
        std::fprintf(stderr, "camheadd: streaming refused: %s\n", s.error().describe().c_str());
        return false;
    }
    std::printf("\nStreaming %dx%d %s panoramas, blend %s, K=%d; LUT %zu bytes (%.2f B/px), "
                "%llu uncovered pixels\n",
                options.stream.width, options.stream.height,
                options.stream.projection == lut::GridType::cpd        ? "constant-pixel-density"
                : options.stream.projection == lut::GridType::cylinder ? "cylindrical"
                                                                       : "equirectangular",
                std::string(lut::blendModeName(options.stream.blend)).c_str(), options.stream.k,
                streamer.lutBytes(),
                double(streamer.lutBytes()) / (double(options.stream.width) * options.stream.height),
                static_cast<unsigned long long>(streamer.lutStats().uncoveredPixels));
    pipeline::SinkOptions sinkOptions;
    sinkOptions.snapshotEvery = options.snapshotEvery;
    sinkOptions.note = [](const std::string& text) { std::printf("camheadd: %s\n", text.c_str()); };
    std::vector<std::unique_ptr<pipeline::FrameSink>> sinks;
    const double nominalFps = 30.0;
    for (const auto& spec : options.outputs) {
        auto sink = pipeline::makeSink(spec, sinkOptions);
        if (!sink) {
            std::fprintf(stderr, "camheadd: %s\n", sink.error().message().c_str());
            return false;
        }
        if (auto s = (*sink)->open(options.stream.width, options.stream.height, nominalFps); !s) {
            std::fprintf(stderr, "camheadd: %s\n", s.error().message().c_str());
            return false;
        }
        sinks.push_back(std::move(*sink));
    }
    const auto wallStart = std::chrono::steady_clock::now();
    const auto virtualStart = platform.clock().now();
    image::Image8 panorama;
    for (int i = 1; i <= options.frames; ++i) {
        if (auto s = streamer.frame(panorama); !s) {
            std::fprintf(stderr, "camheadd: frame %d: %s\n", i, s.error().describe().c_str());
            return false;
        }
        for (auto& sink : sinks)
            if (auto s = sink->write(panorama, std::uint64_t(i)); !s) {
                std::fprintf(stderr, "camheadd: %s\n", s.error().message().c_str());
                return false;
            }
    }
    for (auto& sink : sinks)
        if (auto s = sink->close(); !s) {
            std::fprintf(stderr, "camheadd: %s\n", s.error().message().c_str());
            return false;
        }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
    const double virt = double((platform.clock().now() - virtualStart).count()) / 1e9;
    std::printf("\nStart steps:                  %12s %12s\n",
                platform.emulated() ? "virtual ms" : "clock ms", "wall ms");
    for (const auto& step : streamer.steps())
        std::printf("  %-28s %12.3f %12.1f\n", step.step.c_str(), millis(step.duration),
                    millis(step.wall));
    std::printf("\nCameras:\n  %-6s %-12s %-8s\n", "slot", "exposure us", "gain");
    for (std::size_t c = 0; c < streamer.exposuresUs().size(); ++c)
        std::printf("  %-6zu %-12.1f %-8.3f\n", c, streamer.exposuresUs()[c], streamer.gains()[c]);
    std::printf("\ncamheadd: %llu frames in %.2f s wall (%.2f fps), %.3f s virtual (%.2f fps)\n",
                static_cast<unsigned long long>(streamer.frames()), wall,
                double(streamer.frames()) / wall, virt, virt > 0 ? double(streamer.frames()) / virt : 0.0);
    return true;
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

    platform::EmuOptions emu;
    if (!options.scene.empty()) {
        auto scene = image::readLinear(options.scene);
        if (!scene) {
            std::fprintf(stderr, "camheadd: scene: %s\n", scene.error().describe().c_str());
            return 1;
        }
        if (scene->channels != 3) {
            std::fprintf(stderr, "camheadd: scene %s is not an RGB image\n", options.scene.c_str());
            return 1;
        }
        emu.scene = std::make_shared<hal::emu::RadianceMap>(scene->width, scene->height,
                                                            std::move(scene->samples));
    }
    emu.physics.noise = options.noise;
    auto platform = platform::openPlatform(desc, emu);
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
    const int bringupCode = report->sensorsUp() == report->sensors.size() ? 0 : 3;
    if (options.frames == 0)
        return bringupCode;
    return stream(**platform, *report, options) ? bringupCode : 1;
}
