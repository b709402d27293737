// camhead-lut: build, inspect and verify stitcher LUTs from a rig calibration.
#include "camhead/base/json.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/lut_mesh.hpp"
#include "camhead/lut/partition.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/image/image.hpp"
#include "camhead/pictures/lut_pictures.hpp"
#include "camhead/version.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cctype>
#include <fstream>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>
#include <string>
#include <vector>

namespace {

using namespace camhead;
using nlohmann::json;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr double kDegree = std::numbers::pi / 180;

const char* const kUsage = R"(usage:
  camhead-lut build --rig FILE [--format camhead|opencv|kalibr|surround360]
                    --projection equirect|cpd|cylinder|rectilinear --width W --height H
                    [--blend nearest|feather|gaussian] [--sigma-d N] [--sigma-r X]
                    [--confidence X] [--max-cameras K]
                    [--lon-range MIN,MAX] [--lat-range MIN,MAX|auto] (degrees; a zoomed region;
                                      auto: the band the rig's cameras see)
                    [--view YAW,PITCH,ROLL,HFOV]                      (degrees; rectilinear)
                    [--threads N] [--max-design-cameras N]
                    [--lut-format v1|v2] [--tile 16|32|64]  (v2: the mesh format; default v1)
                    --out FILE.lut [--report FILE.json]
                    [--coverage-png FILE] [--seams-png FILE]
      (PNG maps with a title and a legend strip below: the cameras' colours, or the
       number of cameras seeing each pixel and the seams)
  camhead-lut info FILE.lut [--json]
  camhead-lut verify FILE.lut --rig FILE [--format F] [--against V1.lut] [--json]
      (a v2 file: rebuilt and compared byte for byte, its decoded positions proven against the
       camera model; --against: its decoded records compared with a v1 LUT's)
  camhead-lut partition --rig FILE [--format F] --lut FILE.lut --boards N [--assign FILE.json]
                        --out DIR [--json]
      (N cluster boards by camera ownership: DIR/board<i>.lut and DIR/partition.json;
       default assignment: N contiguous groups by camera index; FILE.json:
       {"boards": [[0, 1, "cam2"], ...]}, camera indices or ids; docs/lut-partition.md)
  camhead-lut verify --partition DIR [--lut FILE.lut] [--rig FILE [--format F]] [--json]
      (the source LUT defaults to the one the manifest names)
  camhead-lut --version
a LUT holds at most 1 GiB of entries (W x H x K x 8 bytes: 8192x4096 with K=4); a v2 LUT is
at most 4096x2048 (one stitcher's max_out_width x max_out_height), its cameras at most 4096 px
exit status: 0 ok, 1 failure (including a verify mismatch), 2 usage
)";

struct UsageError {
    std::string message;
};

// --name value pairs after the command; positional arguments kept in order.
class Arguments {
public:
    Arguments(int argc, char** argv, int first, const std::vector<std::string>& valued,
              const std::vector<std::string>& flags)
    {
        for (int i = first; i < argc; ++i) {
            const std::string arg = argv[i];
            if (arg.rfind("--", 0) != 0) {
                positional_.push_back(arg);
                continue;
            }
            const std::string name = arg.substr(2);
            if (std::find(flags.begin(), flags.end(), name) != flags.end()) {
                values_[name] = "1";
            } else if (std::find(valued.begin(), valued.end(), name) != valued.end()) {
                if (i + 1 >= argc)
                    throw UsageError{arg + " needs a value"};
                values_[name] = argv[++i];
            } else {
                throw UsageError{"unknown option " + arg};
            }
        }
    }

    std::optional<std::string> get(const std::string& name) const
    {
        auto it = values_.find(name);
        return it == values_.end() ? std::nullopt : std::optional<std::string>(it->second);
    }
    std::string required(const std::string& name) const
    {
        auto value = get(name);
        if (!value)
            throw UsageError{"--" + name + " is required"};
        return *value;
    }
    bool has(const std::string& name) const { return values_.contains(name); }
    const std::vector<std::string>& positional() const { return positional_; }

private:
    std::map<std::string, std::string> values_;
    std::vector<std::string> positional_;
};

double parseNumber(const std::string& option, const std::string& text)
{
    std::size_t used = 0;
    double value = 0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(value))
        throw UsageError{"--" + option + ": \"" + text + "\" is not a number"};
    return value;
}

// A whole decimal number: "1e3", "1000.0", "+5" and "0x10" are refused, not read as numbers.
int parseInteger(const std::string& option, const std::string& text, int min, int max)
{
    bool whole = !text.empty() && text.size() <= 12 && text != "-";
    for (std::size_t i = 0; whole && i < text.size(); ++i)
        whole = std::isdigit(static_cast<unsigned char>(text[i])) || (i == 0 && text[i] == '-');
    const long long value = whole ? std::stoll(text) : 0;
    if (!whole || value < min || value > max)
        throw UsageError{"--" + option + ": " + text + " is not an integer from " +
                         std::to_string(min) + " to " + std::to_string(max)};
    return int(value);
}

std::vector<double> parseList(const std::string& option, const std::string& text, std::size_t count)
{
    std::vector<double> values;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, ','))
        values.push_back(parseNumber(option, item));
    if (values.size() != count)
        throw UsageError{"--" + option + ": expected " + std::to_string(count) +
                         " comma-separated numbers, got \"" + text + "\""};
    return values;
}

calib::RigFormat parseFormat(const Arguments& args)
{
    const auto name = args.get("format").value_or("camhead");
    const auto format = calib::rigFormatFromName(name);
    if (!format)
        throw UsageError{"--format: \"" + name + "\" is not camhead, opencv, kalibr or surround360"};
    return *format;
}

// A number for people: 3 decimals at most, trailing zeros dropped (16.000732421875 -> 16.001).
std::string rounded(double value)
{
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.3f", value);
    std::string text = buffer;
    if (text.find('.') != std::string::npos) {
        while (text.back() == '0')
            text.pop_back();
        if (text.back() == '.')
            text.pop_back();
    }
    return text == "-0" ? "0" : text;
}

// A JSON value for the human output of info: floating-point numbers rounded, objects as
// key: value lists; --json keeps full precision.
std::string humanValue(const json& value)
{
    if (value.is_number_float())
        return rounded(value.get<double>());
    if (value.is_object()) {
        std::string text = "{";
        for (const auto& [key, item] : value.items())
            text += (text.size() > 1 ? ", " : "") + key + ": " + humanValue(item);
        return text + "}";
    }
    return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

// Set when --json is anywhere on the command line: a failure is then one JSON object on
// stdout ({"ok":false,"error":...,"exit":N}), as in camhead-calib and camhead-flash.
bool jsonOutput = false;

int failWith(const std::string& message, int status)
{
    if (jsonOutput)
        std::cout << json{{"ok", false}, {"error", message}, {"exit", status}}.dump(
                         -1, ' ', false, json::error_handler_t::replace)
                  << "\n";
    else
        std::cerr << "camhead-lut: " << message << "\n" << (status == kExitUsage ? kUsage : "");
    return status;
}

int failWith(const Error& error) { return failWith(error.describe(), kExitFailure); }

Status writeJson(const std::string& file, const json& document)
{
    const std::string text = document.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
    return writeFileAtomic(file, text);
}

lut::GridParams gridFromArguments(const Arguments& args)
{
    const auto projectionName = args.required("projection");
    const auto type = lut::gridTypeFromName(projectionName);
    if (!type)
        throw UsageError{"--projection: \"" + projectionName +
                         "\" is not equirect, cpd, cylinder or rectilinear"};
    const int width = parseInteger("width", args.required("width"), 1, 65535);
    const int height = parseInteger("height", args.required("height"), 1, 65535);
    auto params = lut::PanoramaGrid::defaults(*type, width, height);
    if (auto range = args.get("lon-range")) {
        const auto v = parseList("lon-range", *range, 2);
        if (!(v[0] < v[1]) || v[0] < -180 || v[1] > 180)
            throw UsageError{"--lon-range: " + *range + ": MIN,MAX with MIN below MAX, within -180..180 degrees"};
        params.lonMin = v[0] * kDegree;
        params.lonMax = v[1] * kDegree;
    }
    if (auto range = args.get("lat-range")) {
        if (*type == lut::GridType::rectilinear)
            throw UsageError{"--lat-range applies to equirect, cpd and cylinder (a rectilinear view takes --view)"};
        if (*range != "auto") { // auto: set from the rig by applyAutoLatitudes
            const auto v = parseList("lat-range", *range, 2);
            if (v[0] < -90 || v[1] > 90)
                throw UsageError{"--lat-range: " + *range + ": latitudes must lie within -90..90 degrees"};
            if (!(v[0] < v[1]))
                throw UsageError{"--lat-range: " + *range + ": MIN must be below MAX"};
            const double limit = lut::kCylinderLatitudeLimit * 180 / std::numbers::pi;
            if (*type == lut::GridType::cylinder && (v[0] <= -limit || v[1] >= limit))
                throw UsageError{"--lat-range: " + *range +
                                 ": a cylinder cannot reach the poles (latitudes strictly within +-89.9999 degrees)"};
            params.latMin = v[0] * kDegree;
            params.latMax = v[1] * kDegree;
        }
    }
    if (auto view = args.get("view")) {
        if (*type != lut::GridType::rectilinear)
            throw UsageError{"--view applies to --projection rectilinear only"};
        const auto v = parseList("view", *view, 4);
        params.yaw = v[0] * kDegree;
        params.pitch = v[1] * kDegree;
        params.roll = v[2] * kDegree;
        params.hfov = v[3] * kDegree;
    }
    return params;
}

// --lat-range auto: the band the rig's cameras see, fitted to the grid's rows (lut::autoLatitudes), printed.
Status applyAutoLatitudes(const calib::Rig& rig, lut::GridParams& params)
{
    auto band = lut::autoLatitudes(rig, params);
    if (!band && band.error().code() == Errc::invalid_argument) // a cylinder and a pole
        throw UsageError{"--lat-range auto: " + band.error().message() + "; give --lat-range MIN,MAX"};
    if (!band)
        return fail(Error(band.error()).context("--lat-range auto: "));
    params.latMin = band->min;
    params.latMax = band->max;
    std::cout << "latitude range (auto, from rig " << rig.name << "): " << rounded(band->min / kDegree)
              << " to " << rounded(band->max / kDegree) << " degrees\n";
    return ok();
}

lut::BuildOptions optionsFromArguments(const Arguments& args)
{
    lut::BuildOptions options;
    const auto blendName = args.get("blend").value_or("gaussian");
    const auto blend = lut::blendModeFromName(blendName);
    if (!blend)
        throw UsageError{"--blend: \"" + blendName + "\" is not nearest, feather or gaussian"};
    options.blend = *blend;
    if (auto v = args.get("sigma-d"))
        options.sigmaD = parseNumber("sigma-d", *v);
    if (auto v = args.get("sigma-r"))
        options.sigmaR = parseNumber("sigma-r", *v);
    if (auto v = args.get("confidence"))
        options.confidenceThreshold = parseNumber("confidence", *v);
    if (auto v = args.get("max-cameras"))
        options.k = parseInteger("max-cameras", *v, 1, options.maxK);
    if (auto v = args.get("threads"))
        options.threads = parseInteger("threads", *v, 1, 256);
    return options;
}

json cameraCounts(const lut::Lut& table)
{
    json cameras = json::array();
    for (const auto& camera : table.cameras)
        cameras.push_back({{"id", camera.id}, {"pixels", camera.pixels}, {"width", camera.width},
                           {"height", camera.height}});
    return cameras;
}

int runBuild(int argc, char** argv)
{
    const Arguments args(argc, argv, 2,
                         {"rig", "format", "projection", "width", "height", "blend", "sigma-d",
                          "sigma-r", "confidence", "max-cameras", "lon-range", "lat-range", "view",
                          "threads", "out", "report", "coverage-png", "seams-png",
                          "max-design-cameras", "lut-format", "tile"},
                         {});
    if (!args.positional().empty())
        throw UsageError{"unexpected argument " + args.positional().front()};
    const auto rigFile = args.required("rig");
    const auto format = parseFormat(args);
    const auto out = args.required("out");
    const std::string lutFormat = args.get("lut-format").value_or("v1");
    if (lutFormat != "v1" && lutFormat != "v2")
        throw UsageError{"--lut-format: \"" + lutFormat + "\" is not v1 or v2"};
    lut::MeshOptions meshOptions;
    if (auto v = args.get("tile")) {
        if (lutFormat != "v2")
            throw UsageError{"--tile applies to --lut-format v2"};
        meshOptions.tile = parseInteger("tile", *v, 16, 64);
        if (meshOptions.tile != 16 && meshOptions.tile != 32 && meshOptions.tile != 64)
            throw UsageError{"--tile: " + *v + " is not 16, 32 or 64"};
    }
    auto params = gridFromArguments(args);
    auto options = optionsFromArguments(args);
    options.recordOverlap = args.has("seams-png") || args.has("report");
    // Before the rig is read or anything allocated: a size the builder would refuse.
    if (const auto entryBytes = lut::lutEntryBytes(params.width, params.height, options.k);
        entryBytes > lut::kMaxLutEntryBytes)
        throw UsageError{"--width/--height: " + std::to_string(params.width) + "x" +
                         std::to_string(params.height) + " with K=" + std::to_string(options.k) +
                         " needs " + std::to_string(entryBytes >> 20) +
                         " MiB of LUT entries, more than the " +
                         std::to_string(lut::kMaxLutEntryBytes >> 20) + " MiB maximum"};
    // A v2 LUT is one stitcher's output at most (its reader refuses more), refused before the
    // v1 reference is built.
    if (lutFormat == "v2" && (params.width > lut::MeshFormat::kMaxWidth || params.height > lut::MeshFormat::kMaxHeight))
        throw UsageError{"--width/--height: " + std::to_string(params.width) + "x" + std::to_string(params.height) +
                         " is larger than a v2 LUT's " + std::to_string(lut::MeshFormat::kMaxWidth) + "x" +
                         std::to_string(lut::MeshFormat::kMaxHeight) +
                         " maximum (the stitcher's max_out_width x max_out_height)"};
    // The cameras the target design has receivers for: a bigger rig still
    // builds (the LUT may be meant for another design), with a warning.
    std::optional<int> maxDesignCameras;
    if (auto v = args.get("max-design-cameras"))
        maxDesignCameras = parseInteger("max-design-cameras", *v, 1, 63);

    auto rig = calib::loadRig(rigFile, format);
    if (!rig)
        return failWith(rig.error());
    if (maxDesignCameras && rig->cameras.size() > std::size_t(*maxDesignCameras))
        std::cerr << "camhead-lut: warning: rig \"" << rig->name << "\" has " << rig->cameras.size()
                  << " cameras, more than the " << *maxDesignCameras
                  << " the design takes (--max-design-cameras); cameras from index "
                  << *maxDesignCameras << " on have no receiver\n";
    if (args.get("lat-range") == "auto")
        if (auto status = applyAutoLatitudes(*rig, params); !status)
            return failWith(status.error());
    auto grid = lut::PanoramaGrid::create(params);
    if (!grid)
        return failWith(grid.error());
    const auto start = std::chrono::steady_clock::now();
    auto built = lut::buildLut(*rig, *grid, options);
    const auto buildMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!built)
        return failWith(built.error());
    std::optional<lut::MeshBuildResult> mesh;
    if (lutFormat == "v2") {
        auto meshBuilt = lut::buildMeshLut(*rig, *grid, options, meshOptions, built->lut);
        if (!meshBuilt)
            return failWith(meshBuilt.error());
        mesh = std::move(*meshBuilt);
    }
    const std::size_t v1Bytes = lut::LutFormat::headerBytes(built->lut.cameras.size()) +
                                built->lut.entries.size() * lut::LutFormat::kEntryBytes;
    auto bytes = mesh ? lut::serializeMeshLut(mesh->mesh) : lut::serializeLut(built->lut);
    if (!bytes)
        return failWith(bytes.error());
    if (auto status = writeFileAtomic(out, *bytes); !status)
        return failWith(status.error());
    const auto totalMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

    // The stitcher's records: v1's, or those the v2 mesh decodes to.
    if (mesh)
        built->lut = lut::decodeMeshLut(mesh->mesh);
    const auto& table = built->lut;
    const auto& stats = built->stats;
    const double pixels = double(table.pixelCount());
    std::uint64_t doubleCovered = 0;
    for (auto count : stats.overlap)
        doubleCovered += count >= 2;
    json report = {
        {"rig", rig->name},
        {"format_version", mesh ? 2 : 1},
        {"projection", lut::gridTypeName(params.type)},
        {"blend", lut::blendModeName(options.blend)},
        {"k", options.k},
        {"width", params.width},
        {"height", params.height},
        {"lat_range_deg", {params.latMin / kDegree, params.latMax / kDegree}},
        {"cameras", cameraCounts(table)},
        {"uncovered_pixels", mesh ? mesh->stats.uncoveredPixels : stats.uncoveredPixels},
        {"uncovered_fraction", double(mesh ? mesh->stats.uncoveredPixels : stats.uncoveredPixels) / pixels},
        {"seen_by_two_or_more_fraction", stats.overlap.empty() ? 0.0 : double(doubleCovered) / pixels},
        {"bytes", bytes->size()},
        {"bytes_per_pixel", double(bytes->size()) / pixels},
        {"ddr_read_bytes_per_frame", bytes->size()},
        {"position_error_px", {{"max", stats.positionErrorMax}, {"mean", stats.positionErrorMean}}},
        {"contributions", mesh ? mesh->stats.contributions : stats.contributions},
        {"interpolated_contributions", stats.interpolatedContributions},
        {"calibration_hash", hex(table.calibrationHash, 16)},
        {"build_ms", mesh ? totalMs : buildMs},
    };
    if (mesh) {
        const auto& m = mesh->stats;
        report["position_error_px"] = {{"max", m.position.max}, {"p99", m.position.p99}, {"mean", m.position.mean}};
        report["sampled_position_error_px"] = {{"max", m.sampled.max}, {"p99", m.sampled.p99}, {"mean", m.sampled.mean}};
        report.erase("interpolated_contributions");
        json bySize = json::object();
        for (std::size_t i = 0; i < m.leavesBySize.size(); ++i)
            if (m.leavesBySize[i])
                bySize[std::to_string(1 << i)] = m.leavesBySize[i];
        report["mesh"] = {{"tile", mesh->mesh.tile},
                          {"min_tile", mesh->mesh.minTile},
                          {"leaves", m.leaves},
                          {"leaves_by_edge", bySize},
                          {"slots", m.slots},
                          {"failed_pixels", m.failedPixels},
                          {"camera_set_differs_from_v1", m.cameraSetDiffers},
                          {"v1_bytes", v1Bytes},
                          {"v1_bytes_per_pixel", double(v1Bytes) / pixels}};
    }
    if (auto file = args.get("report"))
        if (auto status = writeJson(*file, report); !status)
            return failWith(status.error());
    if (auto file = args.get("coverage-png"))
        if (auto status = image::writePng(*file, pictures::annotatedCoverage(table)); !status)
            return failWith(status.error());
    if (auto file = args.get("seams-png"))
        if (auto status = image::writePng(*file, pictures::annotatedSeams(table, stats.overlap)); !status)
            return failWith(status.error());
    std::cout << out << ": " << params.width << "x" << params.height << " "
              << lut::gridTypeName(params.type) << ", " << lut::blendModeName(options.blend)
              << ", K=" << options.k << ", v" << (mesh ? 2 : 1) << ", " << bytes->size() << " bytes ("
              << rounded(double(bytes->size()) / pixels) << " per pixel), uncovered "
              << (mesh ? mesh->stats.uncoveredPixels : stats.uncoveredPixels);
    if (mesh) {
        const auto& m = mesh->stats;
        std::cout << ", mesh position error max " << rounded(m.position.max) << " p99 " << rounded(m.position.p99)
                  << " mean " << rounded(m.position.mean) << " px (u12.4 record: max " << rounded(m.sampled.max)
                  << "), " << m.leaves << " leaves, " << m.failedPixels << " pixels above tolerance, built in "
                  << rounded(totalMs) << " ms\n";
        return kExitOk;
    }
    std::cout << ", position error max " << rounded(stats.positionErrorMax)
              << " px mean " << rounded(stats.positionErrorMean) << " px, built in "
              << rounded(buildMs) << " ms\n";
    return kExitOk;
}

// Whether FILE starts like a v2 (mesh) LUT.
bool isMeshFile(const std::string& file)
{
    std::ifstream in(file, std::ios::binary);
    std::array<std::uint8_t, 8> head{};
    in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    return in.gcount() == std::streamsize(head.size()) && lut::lutFileVersion(head) == 2;
}

json describeLut(const lut::Lut& table, std::size_t bytes)
{
    const auto& g = table.grid;
    return {{"width", g.width},
            {"height", g.height},
            {"projection", lut::gridTypeName(g.type)},
            {"grid_deg",
             {{"lon_min", g.lonMin / kDegree}, {"lon_max", g.lonMax / kDegree},
              {"lat_min", g.latMin / kDegree}, {"lat_max", g.latMax / kDegree},
              {"yaw", g.yaw / kDegree}, {"pitch", g.pitch / kDegree}, {"roll", g.roll / kDegree},
              {"hfov", g.hfov / kDegree}}},
            {"k", table.k},
            {"blend", lut::blendModeName(table.blend)},
            {"sigma_d", table.sigmaD},
            {"sigma_r", table.sigmaR},
            {"confidence_threshold", table.confidenceThreshold},
            {"calibration_hash", hex(table.calibrationHash, 16)},
            {"header_bytes", lut::LutFormat::headerBytes(table.cameras.size())},
            {"bytes", bytes},
            {"bytes_per_pixel", double(bytes) / double(table.pixelCount())},
            {"cameras", cameraCounts(table)}};
}

int runInfo(int argc, char** argv)
{
    const Arguments args(argc, argv, 2, {}, {"json"});
    if (args.positional().size() != 1)
        throw UsageError{"info takes one LUT file"};
    const auto file = args.positional().front();
    auto table = lut::readAnyLutFile(file);
    if (!table)
        return failWith(table.error());
    const auto bytes = std::filesystem::file_size(file);
    json info = describeLut(*table, static_cast<std::size_t>(bytes));
    int version = 1;
    if (auto raw = isMeshFile(file) ? readFileLimited(file, bytes) : Result<std::vector<std::uint8_t>>(fail(Errc::unsupported, ""));
        raw && lut::lutFileVersion(*raw) == 2) {
        auto mesh = lut::parseMeshLut(*raw, file);
        if (!mesh)
            return failWith(mesh.error());
        version = 2;
        info["header_bytes"] = bytes - mesh->body.size();
        info["mesh"] = {{"tile", mesh->tile}, {"min_tile", mesh->minTile}, {"leaves", mesh->leaves},
                        {"mesh_bytes", mesh->body.size()}};
        // The builder's proof against the camera model, as recorded in the header.
        info["position_error_px"] = {{"max", mesh->recordedError[0] / 65536.0},
                                     {"p99", mesh->recordedError[1] / 65536.0},
                                     {"mean", mesh->recordedError[2] / 65536.0}};
        info["v1_bytes_per_pixel"] =
            double(lut::LutFormat::headerBytes(table->cameras.size()) + table->entries.size() * 8) /
            double(table->pixelCount());
    }
    info["format_version"] = version;
    if (args.has("json")) {
        std::cout << info.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
        return kExitOk;
    }
    std::cout << file << ": camhead LUT v" << version << ", " << info["width"]
              << "x" << info["height"] << " " << lut::gridTypeName(table->grid.type) << "\n";
    for (const auto& [key, value] : info.items())
        if (key != "cameras")
            std::cout << "  " << key << ": " << humanValue(value) << "\n";
    std::cout << "  cameras (" << table->cameras.size() << "):\n";
    for (const auto& camera : table->cameras)
        std::cout << "    " << camera.id << "  " << camera.width << "x" << camera.height << "  "
                  << camera.pixels << " pixels\n";
    return kExitOk;
}

// --assign FILE: {"boards": [[camera, ...], ...]}, each camera its index or its id in the LUT.
Result<std::vector<std::vector<int>>> readAssignment(const std::string& file, const lut::Lut& table)
{
    auto text = readTextFileLimited(file);
    if (!text)
        return fail(text.error());
    auto parsed = parseJsonDocument(*text, file);
    if (!parsed)
        return fail(parsed.error());
    const json& document = *parsed;
    if (!document.is_object() || !document.contains("boards") ||
        !document["boards"].is_array())
        return fail(Errc::parse, file + ": not a JSON object with a \"boards\" array of camera lists");
    for (const auto& [key, value] : document.items())
        if (key != "boards")
            return fail(Errc::parse, file + ": unknown key \"" + key + "\" (the file has only \"boards\")");
    std::vector<std::vector<int>> boards;
    for (const auto& list : document["boards"]) {
        if (!list.is_array())
            return fail(Errc::parse, file + ": board " + std::to_string(boards.size()) + " is not a list of cameras");
        std::vector<int> cameras;
        for (const auto& camera : list) {
            if (camera.is_number_integer()) {
                // An index of the LUT's cameras; nothing wider is truncated into one.
                if (!camera.is_number_unsigned() || camera.get<std::uint64_t>() >= table.cameras.size())
                    return fail(Errc::parse, file + ": camera index " + camera.dump() + " is not one of the LUT's " +
                                                 std::to_string(table.cameras.size()) + " cameras (0.." +
                                                 std::to_string(table.cameras.size() - 1) + ")");
                cameras.push_back(int(camera.get<std::uint64_t>()));
                continue;
            }
            if (!camera.is_string())
                return fail(Errc::parse, file + ": camera " + camera.dump() + " is neither an index nor an id");
            const auto id = camera.get<std::string>();
            const auto it = std::find_if(table.cameras.begin(), table.cameras.end(),
                                         [&](const lut::LutCamera& c) { return c.id == id; });
            if (it == table.cameras.end())
                return fail(Errc::parse, file + ": no camera \"" + id + "\" in the LUT");
            cameras.push_back(int(it - table.cameras.begin()));
        }
        boards.push_back(std::move(cameras));
    }
    return boards;
}

// The rig a LUT was built from: the same calibration hash.
std::optional<std::string> calibrationMismatch(const calib::Rig& rig, const std::string& rigFile,
                                               const lut::Lut& table, const std::string& lutFile)
{
    if (rig.calibrationHash() == table.calibrationHash)
        return std::nullopt;
    return "mismatch: " + lutFile + " was built from calibration " + hex(table.calibrationHash, 16) + ", " +
           rigFile + " is " + hex(rig.calibrationHash(), 16);
}

int runPartition(int argc, char** argv)
{
    const Arguments args(argc, argv, 2, {"rig", "format", "lut", "boards", "assign", "out"}, {"json"});
    if (!args.positional().empty())
        throw UsageError{"unexpected argument " + args.positional().front()};
    const auto rigFile = args.required("rig");
    const auto format = parseFormat(args);
    const auto lutFile = args.required("lut");
    const auto out = args.required("out");
    const int boards = parseInteger("boards", args.required("boards"), 1, int(lut::LutFormat::kMaxCameras));
    auto rig = calib::loadRig(rigFile, format);
    if (!rig)
        return failWith(rig.error());
    auto table = lut::readAnyLutFile(lutFile);
    if (!table)
        return failWith(table.error());
    if (auto mismatch = calibrationMismatch(*rig, rigFile, *table, lutFile))
        return failWith(*mismatch, kExitFailure);
    if (int(table->cameras.size()) < boards)
        throw UsageError{"--boards " + std::to_string(boards) + ": the LUT has only " +
                         std::to_string(table->cameras.size()) + " cameras"};
    auto assignment = lut::contiguousAssignment(int(table->cameras.size()), boards);
    if (auto file = args.get("assign")) {
        auto read = readAssignment(*file, *table);
        if (!read)
            return failWith(read.error());
        // What the file says is checked like the LUT and the rig: a failure (exit 1), not a
        // command-line usage error; only the command line itself is exit 2.
        if (read->size() != std::size_t(boards))
            return failWith(*file + " assigns " + std::to_string(read->size()) + " boards, --boards says " +
                                std::to_string(boards),
                            kExitFailure);
        assignment = std::move(*read);
    }
    const auto start = std::chrono::steady_clock::now();
    auto part = lut::partitionLut(*table, assignment);
    if (!part)
        return failWith(part.error());
    const auto lutBytes = std::filesystem::file_size(lutFile);
    auto summary = lut::writePartition(*part, *table,
                                       {rig->name, std::filesystem::absolute(lutFile).string(), lutBytes}, out);
    if (!summary)
        return failWith(summary.error());
    const auto ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    json report = json::parse(summary->manifest);
    if (args.has("json")) {
        report["ok"] = true;
        report["out"] = out;
        report["partition_ms"] = ms;
        std::cout << report.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
        return kExitOk;
    }
    std::cout << out << ": " << boards << " boards for " << lutFile << " (" << lutBytes << " bytes), "
              << report["border_pixels"] << " border pixels, " << report["border_traffic_bytes_per_frame"]
              << " bytes of partials per frame, board LUTs " << summary->boardLutBytes << " bytes in all, "
              << rounded(ms) << " ms\n";
    for (const auto& board : report["board"])
        std::cout << "  " << board["lut"].get<std::string>() << ": cameras " << board["cameras"].dump() << ", region "
                  << humanValue(board["region"]) << ", owns " << board["owned_pixels"] << " pixels, "
                  << board["border_pixels"] << " border partials, " << board["lut_bytes"] << " bytes, CRC32 "
                  << board["lut_crc32"].get<std::string>() << "\n";
    return kExitOk;
}

int runVerifyPartition(int argc, char** argv)
{
    const Arguments args(argc, argv, 2, {"partition", "lut", "rig", "format"}, {"json"});
    if (!args.positional().empty())
        throw UsageError{"verify --partition takes no LUT file (the source is --lut)"};
    const auto dir = args.required("partition");
    const auto format = parseFormat(args);
    std::string lutFile;
    if (auto given = args.get("lut")) {
        lutFile = *given;
    } else {
        const std::string manifestFile = (std::filesystem::path(dir) / lut::kManifestName).string();
        if (auto regular = requireRegularFile(manifestFile); !regular)
            return failWith(regular.error());
        auto text = readTextFileLimited(manifestFile);
        if (!text)
            return failWith(text.error());
        auto parsed = parseJsonDocument(*text, manifestFile); // syntax, UTF-8, depth, a key twice: which
        if (!parsed)
            return failWith(parsed.error().message(), kExitFailure);
        const json& manifest = *parsed;
        if (!manifest.is_object() || !manifest.contains("source") || !manifest["source"].is_object() ||
            !manifest["source"].contains("lut_file") || !manifest["source"]["lut_file"].is_string())
            return failWith(manifestFile + ": names no source LUT (no string source.lut_file; give --lut)",
                            kExitFailure);
        lutFile = manifest["source"]["lut_file"].get<std::string>();
    }
    auto table = lut::readAnyLutFile(lutFile);
    if (!table)
        return failWith(table.error());
    const auto rigFile = args.get("rig");
    std::optional<calib::Rig> rig;
    if (rigFile) {
        auto loaded = calib::loadRig(*rigFile, format);
        if (!loaded)
            return failWith(loaded.error());
        if (auto mismatch = calibrationMismatch(*loaded, *rigFile, *table, lutFile))
            return failWith(*mismatch, kExitFailure);
        rig = std::move(*loaded);
    }
    auto check = lut::verifyPartition(dir, *table);
    if (!check)
        return failWith("mismatch: " + check.error().message(), kExitFailure);
    // The manifest's rig name is only what the partition was told; with --rig it is checked too.
    if (rig) {
        const json manifest = json::parse(check->manifest, nullptr, false);
        const std::string recorded = manifest.is_object() && manifest.contains("rig") && manifest["rig"].is_string()
                                         ? manifest["rig"].get<std::string>()
                                         : std::string();
        if (recorded != rig->name)
            return failWith("mismatch: " + dir + "/" + lut::kManifestName + ": rig \"" + recorded + "\", " + *rigFile +
                                " is rig \"" + rig->name + "\"",
                            kExitFailure);
    }
    if (args.has("json")) {
        const json report = {{"ok", true},
                             {"partition", dir},
                             {"source_lut", lutFile},
                             {"boards", check->boards},
                             {"pixels", check->pixels},
                             {"contributions", check->contributions},
                             {"border_pixels", check->borderPixels},
                             {"manifest", json::parse(check->manifest)}};
        std::cout << report.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
        return kExitOk;
    }
    std::cout << dir << ": matches " << lutFile << ": " << check->boards << " boards, " << check->pixels
              << " pixels each owned once (or uncovered), " << check->contributions
              << " contributions each on one board, " << check->borderPixels << " border pixels\n";
    return kExitOk;
}

// The build options a LUT's header records (what verify rebuilds it with), and --threads.
lut::BuildOptions rebuildOptions(const lut::Lut& table, const Arguments& args)
{
    lut::BuildOptions options;
    options.blend = table.blend;
    options.k = table.k;
    options.sigmaD = table.sigmaD;
    options.sigmaR = table.sigmaR;
    options.confidenceThreshold = table.confidenceThreshold;
    if (auto v = args.get("threads"))
        options.threads = parseInteger("threads", *v, 1, 256);
    return options;
}

// verify of a v2 (mesh) file: rebuilt from the rig and compared byte for byte; the rebuild's
// proof (decoded positions against the camera model) printed; --against V1.lut compares the
// decoded records with a v1 LUT's.
int runVerifyMesh(const Arguments& args, const std::string& file)
{
    auto raw = readFileLimited(file, std::size_t(1) << 31);
    if (!raw)
        return failWith(raw.error());
    auto mesh = lut::parseMeshLut(*raw, file);
    if (!mesh)
        return failWith(mesh.error());
    const lut::Lut decoded = lut::decodeMeshLut(*mesh);
    const auto rigFile = args.required("rig");
    auto rig = calib::loadRig(rigFile, parseFormat(args));
    if (!rig)
        return failWith(rig.error());
    if (auto mismatch = calibrationMismatch(*rig, rigFile, decoded, file))
        return failWith(*mismatch, kExitFailure);
    auto grid = lut::PanoramaGrid::create(mesh->grid);
    if (!grid)
        return failWith(grid.error());
    const lut::BuildOptions options = rebuildOptions(decoded, args);
    auto reference = lut::buildLut(*rig, *grid, options);
    if (!reference)
        return failWith(reference.error());
    lut::MeshOptions meshOptions;
    meshOptions.tile = mesh->tile;
    meshOptions.minTile = mesh->minTile;
    auto rebuilt = lut::buildMeshLut(*rig, *grid, options, meshOptions, reference->lut);
    if (!rebuilt)
        return failWith(rebuilt.error());
    auto bytes = lut::serializeMeshLut(rebuilt->mesh);
    if (!bytes)
        return failWith(bytes.error());
    if (*bytes != *raw)
        return failWith(file + ": differs from the rebuild from " + rigFile, kExitFailure);
    const auto& m = rebuilt->stats;
    const double pixels = double(decoded.pixelCount());
    json report = {{"ok", true},
                   {"format_version", 2},
                   {"bytes", raw->size()},
                   {"bytes_per_pixel", double(raw->size()) / pixels},
                   {"position_error_px", {{"max", m.position.max}, {"p99", m.position.p99}, {"mean", m.position.mean}}},
                   {"sampled_position_error_px", {{"max", m.sampled.max}, {"p99", m.sampled.p99}, {"mean", m.sampled.mean}}},
                   {"failed_pixels", m.failedPixels}};
    if (auto against = args.get("against")) {
        auto v1 = lut::readLutFile(*against);
        if (!v1)
            return failWith(v1.error());
        if (v1->grid.width != decoded.grid.width || v1->grid.height != decoded.grid.height || v1->k != decoded.k)
            return failWith(*against + ": not the same grid and K as " + file, kExitFailure);
        std::uint64_t differs = 0, compared = 0;
        double weightMax = 0, weightSum = 0, positionMax = 0;
        for (std::size_t p = 0; p < decoded.pixelCount(); ++p) {
            const int u = int(p % std::size_t(decoded.grid.width)), v = int(p / std::size_t(decoded.grid.width));
            bool same = true;
            for (int s = 0; s < decoded.k; ++s) {
                const auto a = decoded.at(u, v, s);
                bool found = a.empty();
                for (int t = 0; t < decoded.k && !found; ++t) {
                    const auto b = v1->at(u, v, t);
                    if (b.empty() || b.camera != a.camera)
                        continue;
                    found = true;
                    const double dw = std::abs(a.weightValue() - b.weightValue());
                    weightMax = std::max(weightMax, dw);
                    weightSum += dw;
                    ++compared;
                    positionMax = std::max(positionMax, std::hypot(a.sourceX() - b.sourceX(), a.sourceY() - b.sourceY()));
                }
                same = same && found;
            }
            differs += !same;
        }
        report["against_v1"] = {{"file", *against},
                                {"v1_bytes", std::filesystem::file_size(*against)},
                                {"pixels_with_other_cameras", differs},
                                {"weight_difference", {{"max", weightMax}, {"mean", compared ? weightSum / double(compared) : 0.0}}},
                                {"record_position_difference_px_max", positionMax}};
    }
    if (jsonOutput) {
        std::cout << report.dump(2, ' ', false, json::error_handler_t::replace) << "\n";
        return kExitOk;
    }
    std::cout << file << ": matches " << rigFile << " (v2 mesh, " << raw->size() << " bytes, "
              << rounded(double(raw->size()) / pixels) << " per pixel)\n";
    for (const auto& [key, value] : report.items())
        if (key != "ok")
            std::cout << "  " << key << ": " << humanValue(value) << "\n";
    return kExitOk;
}

int runVerify(int argc, char** argv)
{
    for (int i = 2; i < argc; ++i)
        if (std::string_view(argv[i]) == "--partition")
            return runVerifyPartition(argc, argv);
    const Arguments args(argc, argv, 2, {"rig", "format", "threads", "against"}, {"json"});
    if (args.positional().size() != 1)
        throw UsageError{"verify takes one LUT file"};
    const auto file = args.positional().front();
    if (isMeshFile(file))
        return runVerifyMesh(args, file);
    if (args.has("against"))
        throw UsageError{"--against compares a v2 (mesh) LUT with a v1 one"};
    const auto rigFile = args.required("rig");
    const auto format = parseFormat(args);
    auto table = lut::readLutFile(file);
    if (!table)
        return failWith(table.error());
    auto rig = calib::loadRig(rigFile, format);
    if (!rig)
        return failWith(rig.error());
    if (auto mismatch = calibrationMismatch(*rig, rigFile, *table, file))
        return failWith(*mismatch, kExitFailure);
    auto grid = lut::PanoramaGrid::create(table->grid);
    if (!grid)
        return failWith(grid.error());
    const lut::BuildOptions options = rebuildOptions(*table, args);
    auto rebuilt = lut::buildLut(*rig, *grid, options);
    if (!rebuilt)
        return failWith(rebuilt.error());
    for (std::size_t i = 0; i < table->entries.size(); ++i) {
        if (table->entries[i] != rebuilt->lut.entries[i]) {
            const std::size_t pixel = i / std::size_t(table->k);
            std::cerr << "camhead-lut: mismatch: " << file << ": pixel ("
                      << pixel % std::size_t(table->grid.width) << ", "
                      << pixel / std::size_t(table->grid.width) << ") slot " << i % std::size_t(table->k)
                      << " differs from the rebuild\n";
            return kExitFailure;
        }
    }
    for (std::size_t i = 0; i < table->cameras.size(); ++i)
        if (table->cameras[i].id != rebuilt->lut.cameras[i].id ||
            table->cameras[i].pixels != rebuilt->lut.cameras[i].pixels) {
            std::cerr << "camhead-lut: mismatch: " << file << ": camera table entry " << i
                      << " differs from the rebuild\n";
            return kExitFailure;
        }
    std::cout << file << ": matches " << rigFile << " (" << table->entries.size()
              << " contributions)\n";
    return kExitOk;
}

} // namespace

int main(int argc, char** argv)
{
    for (int i = 1; i < argc; ++i)
        if (std::string_view(argv[i]) == "--json")
            jsonOutput = true;
    try {
        if (argc < 2)
            throw UsageError{"missing command"};
        const std::string command = argv[1];
        // COMMAND --help: the usage, as for camhead-lut --help.
        for (int i = 2; i < argc; ++i)
            if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") {
                std::cout << kUsage;
                return kExitOk;
            }
        if (command == "build")
            return runBuild(argc, argv);
        if (command == "info")
            return runInfo(argc, argv);
        if (command == "verify")
            return runVerify(argc, argv);
        if (command == "partition")
            return runPartition(argc, argv);
        if (command == "--version") {
            std::cout << versionText("camhead-lut");
            return kExitOk;
        }
        if (command == "--help" || command == "-h" || command == "help") {
            std::cout << kUsage;
            return kExitOk;
        }
        throw UsageError{"unknown command \"" + command + "\""};
    } catch (const UsageError& error) {
        return failWith(error.message, kExitUsage);
    }
}
