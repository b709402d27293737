// camheadd: the camera-head daemon: bring-up, inventory, streaming panoramas, control socket.
// main() runs the steps; the run after bring-up is the Daemon (daemon.hpp).
#include "daemon.hpp"
#include "inventory.hpp"
#include "log.hpp"
#include "options.hpp"
#include "preflight.hpp"
#include "stop_signal.hpp"

#include "camhead/board/board.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/output/sinks.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/pipeline/exposure_modes.hpp"
#include "camhead/platform/emu_head.hpp"
#include "camhead/version.hpp"
#include "camhead/base/file_io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

using namespace camhead;

namespace {

// What the emulated head renders (the scene, its rotation, sensor noise, the truth rig) and
// the faults it injects, from the flags; the flags that work on emulated boards only are
// refused for hardware. Logs what is wrong; returns the exit code (exitOk to go on).
int emulatorOptions(const app::Options& options, const board::Board& desc, app::Log& log, platform::EmuOptions& emu)
{
    if (!options.scene.empty()) {
        auto scene = image::readLinear(options.scene);
        if (!scene) {
            log.error("scene", "--scene: " + scene.error().describe());
            return app::exitUsage;
        }
        if (scene->channels != 3) {
            log.error("scene", "--scene " + options.scene + " is not an RGB image");
            return app::exitUsage;
        }
        emu.scene = std::make_shared<hal::emu::RadianceMap>(scene->width, scene->height, std::move(scene->samples));
    }
    if (options.scene.empty() && desc.emulated && options.frames != 0 && desc.role != board::Role::concentrator)
        log.warn("scene", "no --scene: the emulated sensors of " + desc.name +
                              " view a black scene (give --scene FILE; tools/camhead run uses the shared photo)");
    emu.physics.noise = options.noise;
    emu.sceneYawRateDegPerS = options.sceneYawRate;
    if (!options.emuTruthRig.empty()) {
        if (!desc.emulated) {
            log.error("emu-truth-rig", "--emu-truth-rig works on emulated boards only; " + desc.name + " is hardware");
            return app::exitUsage;
        }
        auto truth = calib::loadRig(options.emuTruthRig, calib::RigFormat::camhead);
        auto nominal = calib::loadRig(desc.rig, calib::RigFormat::camhead);
        Status usable = !truth ? fail(truth.error()) : !nominal ? fail(nominal.error())
                                                                : calib::checkTruthRig(*nominal, *truth, options.emuTruthRig);
        if (!usable) {
            log.error("emu-truth-rig", "--emu-truth-rig: " + usable.error().describe());
            return app::exitUsage;
        }
        emu.truthRig = options.emuTruthRig;
    }
    if (options.sceneYawRate != 0.0 && !desc.emulated) {
        log.error("scene", "--scene-yaw-rate works on emulated boards only; " + desc.name + " is hardware");
        return app::exitUsage;
    }
    for (const auto& spec : options.injects) {
        const auto* design = regs::findDesign(desc.design);
        auto fault = design ? platform::parseFault(spec, desc, *design) : platform::parseFault(spec);
        if (!fault) {
            log.error("inject", "--inject " + fault.error().message());
            return app::exitUsage;
        }
        if (const auto warning = platform::deprecationWarning(*fault); !warning.empty())
            log.warn("inject", "--inject " + warning);
        emu.faults.push_back(*fault);
    }
    if (!emu.faults.empty() && !desc.emulated) {
        log.error("inject", "--inject works on emulated boards only; " + desc.name + " is hardware");
        return app::exitUsage;
    }
    return app::exitOk;
}

// --lat-range MIN,MAX against the band the rig's cameras see (lut::coveredLatitudes, a bound
// that errs wide), row by row of the grid: a range where every row is outside the band would
// stream black panoramas, a usage error; some rows outside it are said once, with their count.
int checkLatitudes(const app::Options& options, const calib::Rig& rig, app::Log& log)
{
    if (!options.stream.latitudes || options.latAuto)
        return app::exitOk;
    const auto band = lut::coveredLatitudes(rig);
    if (!band)
        return app::exitOk; // the LUT builder says why when it builds
    const auto degrees = [](double radians) {
        char text[32];
        std::snprintf(text, sizeof text, "%.3f", radians * 180 / std::numbers::pi);
        return std::string(text);
    };
    const auto& want = *options.stream.latitudes;
    const std::string seen = "rig " + rig.name + " sees latitudes " + degrees(band->min) + ".." + degrees(band->max) +
                             " degrees (--lat-range auto is that band)";
    // The rows of the panorama as the streamer builds it: a row is black when its centre's
    // latitude is outside the band.
    auto params = lut::PanoramaGrid::defaults(options.stream.projection, options.stream.width, options.stream.height);
    params.latMin = want.min;
    params.latMax = want.max;
    auto grid = lut::PanoramaGrid::create(params);
    if (!grid || options.stream.projection == lut::GridType::rectilinear)
        return app::exitOk; // the streamer says why it refuses the grid
    int black = 0;
    for (int v = 0; v < grid->height(); ++v) {
        const double latitude = std::asin(std::clamp(grid->direction(0, v).z(), -1.0, 1.0));
        black += latitude < band->min || latitude > band->max ? 1 : 0;
    }
    if (black == grid->height()) {
        log.error("lat-range", "--lat-range " + degrees(want.min) + "," + degrees(want.max) +
                                   ": no camera sees these latitudes, the panorama would be black: " + seen);
        return app::exitUsage;
    }
    if (black > 0)
        log.warn("lat-range", "--lat-range " + degrees(want.min) + "," + degrees(want.max) + ": " +
                                  std::to_string(black) + " of " + std::to_string(grid->height()) +
                                  " rows are outside the cameras' band and stay black: " + seen);
    return app::exitOk;
}

// A run that ends before its Daemon exists (the platform or the bring-up refused) still writes
// --stats-json, so a script reads exit_code and error there after every run that got past the
// configuration checks. Returns `code`.
int endBeforeDaemon(const app::Options& options, const board::Board& desc, app::Log& log, int code)
{
    if (options.statsJson.empty())
        return code;
    const nlohmann::json stats = {{"board", desc.name},
                                  {"frames", 0},
                                  {"exit_code", code},
                                  {"error", log.firstError().empty() ? nlohmann::json() : nlohmann::json(log.firstError())}};
    if (auto s = writeFileAtomic(options.statsJson, stats.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
        !s)
        log.error("stats", "--stats-json " + s.error().message());
    return code;
}

// The board, its platform and the bring-up, each step's refusal logged; then the inventory
// and the Daemon's run. Returns the exit code.
int run(const app::Options& options, FILE* out, app::Log& log)
{
    const auto bspDir = options.bspDir.empty() ? board::defaultBspDir() : std::filesystem::path(options.bspDir);
    auto loaded = board::loadBoard(options.board, bspDir);
    if (!loaded) {
        log.error("board", loaded.error().describe());
        // No such board, or a board file that cannot be used (malformed, out of range, too
        // large, a device): a configuration error, found before any bring-up.
        return app::exitUsage;
    }
    const board::Board& desc = *loaded;
    std::fprintf(out, "camheadd: board %s (%s), design %s\n  %s\n", desc.name.c_str(),
                 desc.emulated ? "emulated" : "hardware", desc.design.c_str(), desc.description.c_str());
    if (!options.tileLink.empty() && desc.role == board::Role::single) {
        log.error("tile-link", "--tile-link " + options.tileLink + ": board " + desc.name +
                                   " is a single board (no \"role\": cluster or concentrator in its board file)");
        return app::exitUsage;
    }
    if (options.stream.multibandLevels > 0 && board::isCosimulated(desc, "stitcher")) {
        log.error("blend", "--blend " + pipeline::blendName(options.stream) + ": board " + desc.name +
                               " co-simulates the RTL stitcher, which has no multi-band path (multiband.md)");
        return app::exitUsage;
    }
    platform::EmuOptions emu;
    if (const int code = emulatorOptions(options, desc, log, emu); code != app::exitOk)
        return code;
    // The rig calibration the emulated head renders through and the streamer stitches with:
    // values it refuses are a configuration error, reported before bring-up.
    // A concentrator has no cameras: its rig is the partition's, stitched by the clusters.
    if (!desc.rig.empty() && (desc.emulated || options.frames != 0) && desc.role != board::Role::concentrator) {
        auto rig = calib::loadRig(desc.rig, calib::RigFormat::camhead);
        if (!rig) {
            log.error("rig", "rig: " + rig.error().describe());
            return app::exitUsage;
        }
        // Rig camera i is the sensor of slot i: every slot needs its camera, and a camera
        // without a slot would be stitched from a receiver the board does not have.
        const int cameras = int(rig->cameras.size());
        std::vector<bool> slotted(std::size_t(cameras), false);
        for (const auto& slot : desc.sensors) {
            if (slot.slot >= 0 && slot.slot < cameras)
                slotted[std::size_t(slot.slot)] = true;
            if (slot.slot >= cameras) {
                log.error("rig", "rig " + desc.rig.string() + " has " + std::to_string(cameras) +
                                     " cameras: camera slot " + std::to_string(slot.slot) + " of board " +
                                     desc.name + " has none");
                return app::exitUsage;
            }
        }
        std::string unslotted; // "3, 8..48"
        for (int c = 0; c < cameras;) {
            if (slotted[std::size_t(c)]) {
                ++c;
                continue;
            }
            int last = c;
            while (last + 1 < cameras && !slotted[std::size_t(last + 1)])
                ++last;
            unslotted += (unslotted.empty() ? "" : ", ") + std::to_string(c) +
                         (last > c ? ".." + std::to_string(last) : std::string());
            c = last + 1;
        }
        if (!unslotted.empty()) {
            log.error("rig", "rig " + desc.rig.string() + " has " + std::to_string(cameras) + " cameras but board " +
                                 desc.name + " has no camera slot for cameras " + unslotted +
                                 ": they have no receiver (split a larger rig over boards with camhead-lut partition)");
            return app::exitUsage;
        }
        if (const int code = checkLatitudes(options, *rig, log); code != app::exitOk)
            return code;
    }
    // The paths last, after every check of the board and rig: they make the output
    // directories, which a refused board must not leave behind.
    if (const int code = app::checkBeforeBringup(options, log); code != app::exitOk)
        return code;
    auto platform = platform::openPlatform(desc, emu);
    if (!platform) {
        log.error("platform", platform.error().describe());
        return endBeforeDaemon(options, desc, log, app::exitFailed);
    }
    if (auto s = output::registerOutputSinks(**platform); !s) { // --output hdmi, --output uvc
        log.error("output", s.error().message());
        return endBeforeDaemon(options, desc, log, app::exitFailed);
    }
    log.setClock(&(*platform)->clock());
    for (const auto& fault : emu.faults)
        log.info("inject", "fault injected: " + fault.spec);
    auto report = pipeline::bringUp(**platform);
    if (!report) {
        log.error("bringup", "bring-up refused: " + report.error().describe());
        return endBeforeDaemon(options, desc, log,
                               report.error().code() == Errc::mismatch ? app::exitDesignMismatch : app::exitFailed);
    }
    app::printInventory(out, **platform, *report);
    for (const auto& s : report->sensors)
        if (s.error)
            log.warn("sensor_absent", "camera " + std::to_string(s.slot) + " did not come up: " + s.error->describe());

    app::Daemon daemon{options, log, **platform, *report};
    int code = report->sensorsUp() == report->sensors.size() ? app::exitOk : app::exitDegraded;
    if (options.frames != 0)
        if (const int streamed = daemon.stream(out); streamed != app::exitOk)
            code = streamed;
    if (auto s = daemon.writeStats(code); !s) {
        log.error("stats", s.error().message());
        return app::exitFailed;
    }
    return code;
}

} // namespace

int main(int argc, char** argv)
{
    (void)exposure::registerPipelineModes(); // --ae on, --ae global (firmware/pipeline)
    auto parsed = app::parseOptions(argc, argv);
    if (!parsed) {
        std::fprintf(stderr, "camheadd: %s\n(camheadd --help lists the flags)\n", parsed.error().message().c_str());
        return app::exitUsage;
    }
    const app::Options& options = *parsed;
    if (options.help) {
        app::printUsage(stdout, output::outputSinkUsage());
        return app::exitOk;
    }
    if (options.version) {
        std::fputs(versionText("camheadd").c_str(), stdout);
        return app::exitOk;
    }
    // Text goes to stderr when a sink streams to stdout.
    FILE* out = stdout;
    for (const auto& spec : options.outputs)
        if (spec == "y4m:-" || spec == "y4m444:-")
            out = stderr;
    app::Log log(options.logJson, out);
    app::catchStopSignals();
    return run(options, out, log);
}
