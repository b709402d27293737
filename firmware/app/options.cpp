// Flag and config-file parsing of camheadd: one table of keys, shared by both sources.
#include "options.hpp"
#include "tonemap_names.hpp"

#include "camhead/base/file_io.hpp"
#include "camhead/base/json.hpp"
#include "camhead/pipeline/exposure.hpp"
#include "camhead/pipeline/frame_sink.hpp"
#include "camhead/platform/faults.hpp"
#include "camhead/web/http_server.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <set>

namespace camhead::app {

namespace {

using Json = nlohmann::json;

bool parseCount(const std::string& text, long max, long& out)
{
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end || v < 0 || v > max)
        return false;
    out = v;
    return true;
}

// A finite decimal number within [min, max], the whole text (no leading blanks, no trailing
// characters, no hexadecimal: strtod would read "0x10" as 16).
bool parseReal(const std::string& text, double min, double max, double& out)
{
    if (text.empty() || std::isspace(static_cast<unsigned char>(text.front())) ||
        text.find_first_of("xX") != std::string::npos)
        return false;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(v) || v < min || v > max)
        return false;
    out = v;
    return true;
}

const std::set<std::string> switchKeys = {"log-json", "no-noise", "no-lut-cache", "control-allow-write"};
const std::set<std::string> listKeys = {"output", "inject", "control-write-uid", "view"};
const std::set<std::string> valueKeys = {"board", "bsp-dir", "scene", "frames", "snapshot-every", "ae",
                                         "blend", "projection", "size", "lat-range", "stats-json", "control", "lut-cache",
                                         "hdr", "hdr-ratio", "response", "tonemap", "flow",
                                         "scene-yaw-rate", "emu-truth-rig", "control-group", "control-idle-timeout",
                                         "snapshot-dir", "http", "http-token-file", "http-fps", "tile-link"};

void clearList(Options& o, const std::string& key)
{
    if (key == "output")
        o.outputs.clear();
    else if (key == "inject")
        o.injects.clear();
    else if (key == "view")
        o.stream.views.clear();
    else
        o.controlWriteUids.clear();
}

// Sets one key; `value` is the flag's text. Errors say what is expected.
Status setKey(Options& o, const std::string& key, const std::string& value)
{
    auto bad = [&](const std::string& expected) {
        return fail(Errc::invalid_argument, "takes " + expected + ", got '" + value + "'");
    };
    if (key == "board")
        o.board = value;
    else if (key == "bsp-dir")
        o.bspDir = value;
    else if (key == "scene")
        o.scene = value;
    else if (key == "emu-truth-rig") {
        if (value.empty())
            return bad("a rig file");
        o.emuTruthRig = value;
    }
    else if (key == "scene-yaw-rate") {
        if (!parseReal(value, -3600, 3600, o.sceneYawRate))
            return bad("degrees per second within -3600..3600");
    } else if (key == "stats-json")
        o.statsJson = value;
    else if (key == "tile-link") {
        if (value.rfind("unix:", 0) != 0 && value.rfind("tcp:", 0) != 0)
            return bad("unix:PATH or tcp:HOST:PORT");
        o.tileLink = value;
    }
    else if (key == "control")
        o.control = value;
    else if (key == "control-group") {
        if (value.empty())
            return bad("a group name or number");
        o.controlGroup = value;
    } else if (key == "control-idle-timeout") {
        if (!parseReal(value, 0, 86400, o.controlIdleTimeout))
            return bad("seconds within 0..86400 (0: never)");
    } else if (key == "control-write-uid") {
        long uid = 0;
        if (!parseCount(value, 4294967294L, uid))
            return bad("a numeric user id");
        o.controlWriteUids.push_back(unsigned(uid));
    } else if (key == "snapshot-dir") {
        if (value.empty())
            return bad("a directory");
        o.snapshotDir = value;
    }
    else if (key == "http") {
        if (auto e = web::parseEndpoint(value); !e)
            return fail(e.error());
        o.http = value;
    } else if (key == "http-token-file") {
        if (value.empty())
            return bad("a file");
        o.httpTokenFile = value;
    } else if (key == "http-fps") {
        if (!parseReal(value, 0.1, 120, o.httpFps))
            return bad("frames per second within 0.1..120");
        o.httpFpsSet = true;
    } else if (key == "lut-cache")
        o.lutCache = value;
    else if (key == "frames") {
        if (value == "inf")
            o.frames = -1;
        else if (!parseCount(value, 100'000'000, o.frames))
            return bad("a whole number of frames or 'inf'");
    } else if (key == "snapshot-every") {
        long n = 0;
        if (!parseCount(value, 100'000'000, n))
            return bad("a whole number");
        o.snapshotEvery = int(n);
    } else if (key == "ae") {
        if (value == "cluster") { // a cluster board's exposure control across boards (daemon_cluster.cpp)
            o.ae = value;
            return ok();
        }
        if (auto c = pipeline::makeExposureController(value); !c)
            return fail(c.error());
        o.ae = value;
    } else if (key == "hdr") {
        if (auto s = exposure::parseHdrMode(value, o.hdr); !s)
            return bad("off or pairs");
        o.stream.hdr = o.hdr.hdr == exposure::HdrMode::pairs;
    } else if (key == "hdr-ratio") {
        if (auto s = exposure::parseHdrRatio(value, o.hdr); !s)
            return bad("a ratio 1..256 (4, 8), adaptive or coverage");
    } else if (key == "response") {
        auto text = readTextFileLimited(value);
        if (!text)
            return fail(Errc::invalid_argument, "cannot read '" + value + "': " + text.error().message());
        auto curve = exposure::parseResponseJson(*text, value);
        if (!curve)
            return fail(Errc::invalid_argument, "takes a response file of camhead-calib response: " +
                                                    curve.error().message());
        if (auto s = exposure::checkResponseForMerge(*curve, value); !s)
            return fail(Errc::invalid_argument, s.error().message());
        o.stream.response = std::move(*curve);
    } else if (key == "tonemap") {
        auto op = tonemapFromName(value);
        if (!op)
            return bad("clip, reinhard or log");
        o.stream.tonemap = *op;
    } else if (key == "flow") {
        if (value != "on" && value != "off")
            return bad("on or off");
        o.flow = value == "on";
    } else if (key == "blend") {
        if (!pipeline::parseBlend(value, o.stream))
            return bad("nearest, feather, gaussian or multiband[:1..6]");
    } else if (key == "projection") {
        if (value == "equirect")
            o.stream.projection = lut::GridType::equirect;
        else if (value == "cpd")
            o.stream.projection = lut::GridType::cpd;
        else if (value == "cylinder")
            o.stream.projection = lut::GridType::cylinder;
        else
            return bad("equirect, cpd or cylinder");
    } else if (key == "lat-range") {
        if (value == "auto") {
            o.latAuto = true;
            o.stream.latitudes.reset();
            return ok();
        }
        const auto comma = value.find(',');
        double low = 0, high = 0;
        if (comma == std::string::npos || !parseReal(value.substr(0, comma), -1e300, 1e300, low) ||
            !parseReal(value.substr(comma + 1), -1e300, 1e300, high))
            return bad("MIN,MAX (two numbers of degrees) or auto");
        if (low < -90 || high > 90)
            return bad("latitudes within -90..90 degrees");
        if (!(low < high))
            return bad("MIN,MAX with MIN below MAX");
        o.latAuto = false;
        o.stream.latitudes = lut::LatitudeBand{low * std::numbers::pi / 180, high * std::numbers::pi / 180};
    } else if (key == "size") {
        int w = 0, h = 0;
        char x = 0, extra = 0;
        if (std::sscanf(value.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 || h < 8 ||
            w > 4096 || h > 2048)
            return bad("WxH within 16x8..4096x2048");
        o.stream.width = w;
        o.stream.height = h;
    } else if (key == "output") {
        // hdmi and uvc take an optional argument (their --help lines say hdmi[:...], uvc[:...]).
        if (value.find(':') == std::string::npos && value != "hdmi" && value != "uvc")
            return bad("KIND:ARGUMENT (png:DIR, y4m:PATH, y4m:-), or hdmi or uvc alone");
        o.outputs.push_back(value);
    } else if (key == "inject") {
        o.injects.push_back(value);
    } else if (key == "view") {
        auto view = pipeline::parseView(value);
        if (!view)
            return fail(Errc::invalid_argument, view.error().message());
        for (const auto& other : o.stream.views)
            if (other.name == view->name)
                return fail(Errc::invalid_argument, "'" + value + "': a view named '" + view->name +
                                                        "' is already given (names are unique)");
        if (o.stream.views.size() >= pipeline::kMaxViews)
            return fail(Errc::invalid_argument, "'" + value + "': at most " + std::to_string(pipeline::kMaxViews) +
                                                    " views (each one adds its pixels to the stitcher's frame)");
        o.stream.views.push_back(std::move(*view));
    } else if (key == "log-json")
        o.logJson = value == "true";
    else if (key == "no-noise")
        o.noise = value != "true";
    else if (key == "no-lut-cache")
        o.noLutCache = value == "true";
    else if (key == "control-allow-write")
        o.controlAllowWrite = value == "true";
    else
        return fail(Errc::invalid_argument, "is not a known key");
    return ok();
}

Status loadConfig(const std::string& path, Options& o)
{
    auto contents = readTextFileLimited(path);
    if (!contents)
        return fail(contents.error().code(), contents.error().message() + " (the config file)");
    // Every nlohmann exception (a number like 1e999 included) is a refusal, not an abort.
    auto parsed = parseJsonDocument(*contents, path);
    if (!parsed)
        return fail(parsed.error());
    const Json& config = *parsed;
    if (!config.is_object())
        return fail(Errc::parse, path + ": the config must be a JSON object of flag names");
    for (const auto& [key, value] : config.items()) {
        auto where = [&, k = key](const Error& e) { return fail(Errc::invalid_argument, path + ": key '" + k + "': " + e.message()); };
        if (key == "config")
            return where(Error(Errc::invalid_argument, "a config file cannot name another"));
        if (switchKeys.count(key)) {
            if (!value.is_boolean())
                return where(Error(Errc::invalid_argument, "takes true or false, got " + value.dump()));
            if (auto s = setKey(o, key, value.get<bool>() ? "true" : "false"); !s)
                return where(s.error());
            continue;
        }
        std::vector<std::string> texts;
        auto text = [&](const Json& v) -> bool {
            if (v.is_string())
                texts.push_back(v.get<std::string>());
            else if (v.is_number_integer())
                texts.push_back(std::to_string(v.get<long long>()));
            else if (v.is_number_float()) // "scene-yaw-rate": 84.375
                texts.push_back(v.dump());
            else
                return false;
            return true;
        };
        if (listKeys.count(key) && value.is_array()) {
            for (const auto& item : value)
                if (!text(item))
                    return where(Error(Errc::invalid_argument, "takes strings, got " + item.dump()));
        } else if (!listKeys.count(key) && !valueKeys.count(key)) {
            return where(Error(Errc::invalid_argument, "is not a known key"));
        } else if (!text(value)) {
            return where(Error(Errc::invalid_argument, "takes a string or a number, got " + value.dump()));
        }
        if (listKeys.count(key))
            clearList(o, key);
        for (const auto& t : texts)
            if (auto s = setKey(o, key, t); !s)
                return where(s.error());
    }
    return ok();
}

} // namespace

void printUsage(FILE* out, const std::vector<std::string>& platformOutputs)
{
    std::fprintf(out,
                 "usage: camheadd --board NAME|PATH [--config FILE] [--bsp-dir DIR] [--scene FILE]\n"
                 "                [--frames N|inf] [--output SPEC]... [--snapshot-every N] [--size WxH]\n"
                 "                [--blend nearest|feather|gaussian|multiband[:L]] [--projection equirect|cpd|cylinder]\n"
                 "                [--ae MODE] [--stats-json FILE] [--log-json] [--control SOCKET]\n"
                 "                [--inject FAULT]... [--lut-cache DIR] [--no-lut-cache] [--no-noise]\n"
                 "                [--hdr off|pairs] [--hdr-ratio N|adaptive|coverage] [--response FILE]\n"
                 "                [--tonemap clip|reinhard|log]\n"
                 "                [--flow on|off] [--scene-yaw-rate DEG_PER_S] [--emu-truth-rig RIG]\n"
                 "                [--control-group GROUP]\n"
                 "                [--control-allow-write] [--control-write-uid UID]... [--snapshot-dir DIR]\n"
                 "                [--control-idle-timeout S] [--http ADDR:PORT] [--http-token-file FILE]\n"
                 "                [--http-fps N] [--lat-range MIN,MAX|auto] [--view NAME:YAW,PITCH,HFOV,WxH]...\n"
                 "       camheadd --version | --help\n"
                 "  Loads the board, opens its platform (Linux devices, or the emulated head\n"
                 "  for emu-* boards, whose sensors view --scene), checks the PL design\n"
                 "  identity, powers and probes every sensor and prints the inventory. With\n"
                 "  --frames N it then streams N panoramas (inf: until SIGINT/SIGTERM/SIGHUP) to every\n"
                 "  --output and prints a summary.\n"
                 "  --config FILE    JSON object with the flags' names as keys (\"frames\": 90,\n"
                 "                   \"output\": [\"png:out\"], \"log-json\": true); flags given on\n"
                 "                   the command line override it\n"
                 "  --stats-json F   write frames, fps, bring-up steps, cameras, health at the end,\n"
                 "                   with \"series\" (each camera's exposure and gain per frame, the\n"
                 "                   last 10000 frames) and their chart in F's stem + -exposure.png\n"
                 "  --tile-link EP   a cluster or concentrator board (\"role\" in its board file,\n"
                 "                   docs/tile-link.md): the tile link's endpoint (unix:PATH or\n"
                 "                   tcp:HOST:PORT) instead of the board file's link section's\n"
                 "  --log-json       log events as JSON lines on stderr\n"
                 "  --version        the version, git describe and the PL designs this build expects\n"
                 "  --control PATH   serve the JSON-lines control socket at PATH while streaming\n"
                 "                   (mode 0660; a socket another process listens on is refused, a\n"
                 "                   stale one replaced): status, stats, regs and reg.read for every\n"
                 "                   client; set, reg.write and snapshot only with --control-allow-write\n"
                 "                   (and, with --control-write-uid, only for those user ids); each\n"
                 "                   client's pid, uid and gid are logged; reg.write refuses a\n"
                 "                   register the register map marks as owned by the stream (DMA\n"
                 "                   addresses, layout, LUT, frame sync, CTRL) unless the request\n"
                 "                   has \"force\": true\n"
                 "                   {\"cmd\":\"set\"} takes \"ae\" (an --ae mode), \"blend\" (nearest,\n"
                 "                   feather, gaussian), \"view\" (\"NAME YAW,PITCH,HFOV\": a --view moved,\n"
                 "                   its LUT rebuilt and swapped in before the next frame) and, with --hdr\n"
                 "                   pairs, \"hdr_ratio\" (1..256, \"adaptive\" or \"coverage\"); nothing is\n"
                 "                   applied when one of them is refused\n"
                 "  --control-group G  the socket's group (name or number; default the daemon's)\n"
                 "  --control-idle-timeout S  close a client that sends nothing for S seconds\n"
                 "                   (default 30, 0: never)\n"
                 "  --snapshot-dir DIR  where \"snapshot\" writes: a plain file name in DIR (no '/',\n"
                 "                   not starting with '.'), never overwriting; without a name\n"
                 "                   snapshot-NNNNNN.png; without --snapshot-dir snapshot is refused\n"
                 "  --http ADDR:PORT  serve the web page (live 360-degree view, charts, controls)\n"
                 "                   and the HTTP API while streaming: GET /api/status, /api/stats,\n"
                 "                   /api/regs, /api/rig, /events (per-frame stats, server-sent events),\n"
                 "                   /stream.mjpeg, /snapshot.jpg, /lut/coverage.png, /lut/seams.png;\n"
                 "                   POST /api/set (set's keys) and /api/command (a control-socket\n"
                 "                   request). ADDR 127.0.0.1 (this machine only) or 0.0.0.0 (every\n"
                 "                   interface); PORT 0 picks a free one (logged)\n"
                 "  --http-token-file F  writes over HTTP (set, reg.write, snapshot) need\n"
                 "                   \"Authorization: Bearer <first line of F>\" (F mode 0600, 16..512\n"
                 "                   printable characters); without it every write is refused\n"
                 "  --http-fps N     /stream.mjpeg at most N frames per second (default 5; the\n"
                 "                   encoder runs below the frame loop and skips, never slows it)\n"
                 "  --lat-range MIN,MAX  the latitudes (degrees, -90..90, MIN below MAX) the\n"
                 "                   equirect, cpd or cylinder panorama spans, its --size rows spread\n"
                 "                   over them (default the full sphere; a cylinder stays inside\n"
                 "                   -90..90); auto: the band the rig's cameras see (lowest to highest\n"
                 "                   latitude some camera images, from their models), printed at start\n"
                 "  --view NAME:YAW,PITCH,HFOV,WxH  a rectilinear view (degrees: yaw -180..180 and\n"
                 "                   pitch -90..90 as a rig file's rotation_ypr_deg, horizontal fov 1..150; size\n"
                 "                   16x8..4096x2048) stitched from the camera frames after the panorama\n"
                 "                   in every frame, with its own LUT (cached like the panorama's) and\n"
                 "                   framebuffers: sharper than a crop of the panorama. Up to 4, names\n"
                 "                   unique (letters, digits, '_', '-'); png:DIR writes view-NAME-NNNN.png\n"
                 "                   next to each panorama, y4m:F.y4m a stream F-NAME.y4m per view,\n"
                 "                   hdmi:...,views=NAME,... shows them below the panorama; {\"cmd\":\"set\",\"view\":\"NAME YAW,PITCH,HFOV\"}\n"
                 "                   moves one between frames\n"
                 "  --lut-cache DIR  where built LUTs are cached by calibration hash and grid\n"
                 "                   (default: <build dir>/lut-cache when run from a build tree,\n"
                 "                   else ~/.cache/camhead/lut); --no-lut-cache always builds\n"
                 "  --blend MODE     the LUT's weights: feather (default), gaussian (with its\n"
                 "                   adaptive range term) or nearest; multiband[:L] blends a\n"
                 "                   Gaussian LUT's contributions through Laplacian pyramids of L\n"
                 "                   levels (1..6, default 4; multiband.md), not with --hdr pairs,\n"
                 "                   and not on co-simulated boards (the RTL stitcher has no\n"
                 "                   multi-band path)\n"
                 "  --hdr pairs      long/short exposure classes over the LUT's overlaps (the --ae\n"
                 "                   mode drives the loop) and the stitcher's HDR merge; --hdr-ratio\n"
                 "                   is coverage (the default: both exposures, and so the ratio,\n"
                 "                   placed each frame from the classes' histograms for the most\n"
                 "                   correctly exposed pixels; a fixed --ae pins the long class\n"
                 "                   and places the short one below it; hdr-datapath.md),\n"
                 "                   a fixed ratio\n"
                 "                   long/short 1..256 (4 and 8 as in the reference systems) or\n"
                 "                   adaptive (from the histograms, up to 32);\n"
                 "                   --response FILE (camhead-calib response) is the curve the merge\n"
                 "                   inverts instead of the linear path: one table (RESPONSE_DATA)\n"
                 "                   for every camera, the mean of the file's channels;\n"
                 "                   --tonemap is the stitcher's operator\n"
                 "                   (default clip); --stats-json adds clipped_high_fraction,\n"
                 "                   clipped_low_fraction, dynamic_range_stops, per-camera exposure_class\n"
                 "  --flow on        flow-filter on the panorama's grey: flow-NNNN.png (colour wheel)\n"
                 "                   and flowmag-NNNN.png (magnitude) in every png output's directory\n"
                 "                   at --snapshot-every, and \"flow\" (mean magnitude, 4x2 regions,\n"
                 "                   mean u, v within 30 deg of the equator) in --stats-json\n"
                 "  --scene-yaw-rate R  emulated boards: the scene turns about the vertical at R\n"
                 "                   degrees per second of virtual time, counter-clockwise seen\n"
                 "                   from above (the panorama moves left, negative flow u)\n"
                 "  --emu-truth-rig RIG  emulated boards: the sensors render through this rig (the\n"
                 "                   same cameras and sizes as the board's), the firmware keeps the\n"
                 "                   board's nominal rig, as on a real head (camhead-calib perturb)\n"
                 "Outputs:\n");
    for (const auto& line : pipeline::sinkUsage())
        std::fprintf(out, "  %s\n", line.c_str());
    for (const auto& line : platformOutputs)
        std::fprintf(out, "  %s\n", line.c_str());
    std::fprintf(out, "Exposure modes (--ae):\n");
    for (const auto& line : pipeline::exposureUsage())
        std::fprintf(out, "  %s\n", line.c_str());
    std::fprintf(out, "  cluster    a cluster board: the concentrator's --ae decides over every board's cameras\n");
    std::fprintf(out,
                 "Faults (--inject, emulated boards only; CAM is a sensor slot, FRAME counts from 1;\n"
                 "camhead-diag --emu-fault takes the same):\n"
                 "%s",
                 platform::faultHelp().c_str());
    std::fprintf(out,
                 "Exit codes: 0 ok, 1 refused or failed, 2 usage or config error, 3 some sensors down\n"
                 "(at probe or mid-stream), 4 stopped by SIGINT/SIGTERM/SIGHUP (sensors in standby),\n"
                 "5 the PL design does not match the board.\n");
}

Result<Options> parseOptions(int argc, char** argv)
{
    Options o;
    o.hdr.coverage = true; // --hdr-ratio coverage unless given (hdr-datapath.md)
    // The config file first, so the flags override it.
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--config") {
            if (i + 1 >= argc)
                return fail(Errc::invalid_argument, "--config needs a value");
            if (auto s = loadConfig(argv[i + 1], o); !s)
                return fail(s.error());
        }
    std::set<std::string> listsSeen;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            o.help = true;
            return o;
        }
        if (arg == "--version") {
            o.version = true;
            return o;
        }
        if (arg.rfind("--", 0) != 0)
            return fail(Errc::invalid_argument, "unknown argument '" + arg + "'");
        const std::string key = arg.substr(2);
        if (key == "config") {
            ++i;
            continue;
        }
        std::string value;
        if (switchKeys.count(key)) {
            value = "true";
        } else if (valueKeys.count(key) || listKeys.count(key)) {
            if (i + 1 >= argc)
                return fail(Errc::invalid_argument, arg + " needs a value");
            value = argv[++i];
            if (listKeys.count(key) && listsSeen.insert(key).second)
                clearList(o, key);
        } else {
            return fail(Errc::invalid_argument, "unknown argument '" + arg + "'");
        }
        if (auto s = setKey(o, key, value); !s)
            return fail(Errc::invalid_argument, arg + " " + s.error().message());
    }
    if (o.stream.latitudes && o.stream.projection == lut::GridType::cylinder &&
        (o.stream.latitudes->min <= -lut::kCylinderLatitudeLimit ||
         o.stream.latitudes->max >= lut::kCylinderLatitudeLimit))
        return fail(Errc::invalid_argument, "--lat-range: a cylinder cannot reach the poles: "
                                            "its latitudes must lie strictly within +-89.9999 degrees");
    if (o.stream.multibandLevels > 0 && o.stream.hdr)
        return fail(Errc::invalid_argument, "--blend multiband does not combine with --hdr pairs: the stitcher's "
                                            "multi-band path has no HDR merge (multiband.md)");
    if (o.stream.response && !o.stream.hdr)
        return fail(Errc::invalid_argument, "--response needs --hdr pairs: the stitcher inverts the "
                                            "response in its HDR merge only");
    // hdmi:...,views=NAME,NAME: each a --view (its own framebuffers are what the tiles show).
    for (const auto& spec : o.outputs) {
        const auto at = spec.find("views=");
        if (!spec.starts_with("hdmi:") || at == std::string::npos)
            continue;
        std::string names = spec.substr(at + 6) + ",";
        for (std::size_t start = 0, comma; (comma = names.find(',', start)) != std::string::npos; start = comma + 1) {
            const std::string name = names.substr(start, comma - start);
            if (std::none_of(o.stream.views.begin(), o.stream.views.end(), [&](const auto& v) { return v.name == name; }))
                return fail(Errc::invalid_argument, "--output " + spec + ": no --view named '" + name + "'");
        }
    }
    if (o.board.empty() && !o.version)
        return fail(Errc::invalid_argument, "--board is required");
    return o;
}

} // namespace camhead::app
