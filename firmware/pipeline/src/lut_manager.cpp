// The streamer's LUT: built for the cameras that are up or taken from the cache, and uploaded.
#include "camhead/pipeline/lut_manager.hpp"

#include "camhead/drivers/camrx.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/pipeline/streamer.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <numbers>

namespace camhead::pipeline {

namespace {

// What differs between a LUT's header and the LUT a build with these inputs
// makes ("grid 128x64, wanted 256x128; K 1, wanted 2"); empty when nothing does.
std::string lutMismatch(const lut::Lut& lut, const calib::Rig& rig, const lut::GridParams& grid,
                        const lut::BuildOptions& options)
{
    std::string out;
    auto differs = [&out](const std::string& what, const std::string& has, const std::string& wanted) {
        if (has != wanted)
            out += (out.empty() ? "" : "; ") + what + " " + has + ", wanted " + wanted;
    };
    auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
    differs("grid", size(lut.grid.width, lut.grid.height), size(grid.width, grid.height));
    differs("projection", std::string(lut::gridTypeName(lut.grid.type)), std::string(lut::gridTypeName(grid.type)));
    const auto& g = lut.grid;
    if (g.type == grid.type && (g.lonMin != grid.lonMin || g.lonMax != grid.lonMax || g.latMin != grid.latMin ||
                                g.latMax != grid.latMax || g.yaw != grid.yaw || g.pitch != grid.pitch ||
                                g.roll != grid.roll || g.hfov != grid.hfov))
        out += std::string(out.empty() ? "" : "; ") + "other grid angles";
    differs("K", std::to_string(lut.k), std::to_string(options.k));
    differs("blend", std::string(lut::blendModeName(lut.blend)), std::string(lut::blendModeName(options.blend)));
    differs("calibration hash", hex(lut.calibrationHash, 16), hex(rig.calibrationHash(), 16));
    std::string cameras, wanted;
    for (const auto& c : lut.cameras)
        cameras += (cameras.empty() ? "" : ",") + c.id + ":" + size(c.width, c.height);
    for (const auto& c : rig.cameras)
        wanted += (wanted.empty() ? "" : ",") + c.id + ":" + size(c.width, c.height);
    differs("cameras", "(" + cameras + ")", "(" + wanted + ")");
    return out;
}


// A cache file's name: 16 hex digits of the calibration hash, '-', the grid key, ".lut".
bool isCacheName(const std::string& name)
{
    if (name.size() < 21 || name.substr(name.size() - 4) != ".lut" || name[16] != '-')
        return false;
    return std::all_of(name.begin(), name.begin() + 16, [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

} // namespace

// Every view pose and blend makes a cache file (a panorama LUT is 16 B a pixel): beyond
// kMaxCachedLuts the oldest (by modification time) are removed with their .stats, never
// `keep` (the one just written) and never a file the cache did not name. Best effort: a
// file another daemon removed first, or one that cannot be removed, is left.
void pruneLutCache(const std::filesystem::path& dir, const std::filesystem::path& keep)
{
    std::error_code ec;
    std::vector<std::pair<std::filesystem::file_time_type, std::filesystem::path>> files;
    // Increments without exceptions: another daemon or a view's build thread may remove
    // files while this one lists them.
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const auto& entry = *it;
        std::error_code e;
        if (!entry.is_regular_file(e) || !isCacheName(entry.path().filename().string()) || entry.path() == keep)
            continue;
        const auto when = entry.last_write_time(e);
        if (!e)
            files.emplace_back(when, entry.path());
    }
    if (files.size() + 1 <= kMaxCachedLuts)
        return;
    std::sort(files.begin(), files.end());
    for (std::size_t i = 0; i + kMaxCachedLuts < files.size() + 1; ++i) {
        std::error_code e;
        std::filesystem::remove(files[i].second, e);
        std::filesystem::remove(files[i].second.string() + ".stats", e);
    }
}

namespace {
} // namespace

Status LutManager::build(const calib::Rig& working, const StreamConfig& config, int maxK)
{
    auto params = lut::PanoramaGrid::defaults(config.projection, config.width, config.height);
    if (config.latitudes) {
        params.latMin = config.latitudes->min;
        params.latMax = config.latitudes->max;
    }
    const char* projection = config.projection == lut::GridType::cpd        ? "cpd"
                             : config.projection == lut::GridType::cylinder ? "cylinder"
                                                                            : "equirect";
    // A latitude band is part of the key (the header check catches what the rounding hides).
    char band[64] = "";
    if (config.latitudes)
        std::snprintf(band, sizeof band, "-lat%.6f,%.6f", config.latitudes->min * 180 / std::numbers::pi,
                      config.latitudes->max * 180 / std::numbers::pi);
    return buildGrid(working, params,
                     std::string(projection) + "-" + std::to_string(config.width) + "x" +
                         std::to_string(config.height) + band,
                     config, maxK);
}

Status LutManager::buildGrid(const calib::Rig& working, const lut::GridParams& params, const std::string& key,
                             const StreamConfig& config, int maxK)
{
    if (working.cameras.empty())
        return fail(Errc::refused, "no camera is up; nothing to stitch");
    auto grid = lut::PanoramaGrid::create(params);
    if (!grid)
        return fail(grid.error());
    lut::BuildOptions options;
    options.blend = config.blend;
    options.k = config.k;
    options.maxK = maxK;
    firstSource_ = working.cameras.front();
    std::filesystem::path cached;
    if (!config.lutCache.empty()) {
        char name[320];
        std::snprintf(name, sizeof name, "%016llx-%s-%s-k%d-of%d-b%d.lut",
                      static_cast<unsigned long long>(working.calibrationHash()), key.c_str(),
                      std::string(lut::blendModeName(config.blend)).c_str(), config.k, options.maxK,
                      lut::kBuilderRevision);
        cached = config.lutCache / name;
        if (loadCached(cached, working, grid->params(), options))
            return ok();
    }
    auto built = lut::buildLut(working, *grid, options);
    if (!built)
        return fail(built.error());
    stats_ = built->stats;
    auto bytes = lut::serializeLut(built->lut);
    if (!bytes)
        return fail(bytes.error());
    file_ = std::move(*bytes);
    bytes_ = file_.size();
    source_ = "built";
    if (!cached.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(config.lutCache, ec);
        const std::string stats = "uncovered_pixels " + std::to_string(stats_.uncoveredPixels) + "\n";
        auto st = writeFileAtomic(cached.string() + ".stats", stats);
        if (st)
            st = writeFileAtomic(cached.string(), file_);
        if (!st)
            event_("lut_cache_errors", "LUT cache: " + st.error().message() + " (streaming without caching)");
        else
            source_ = "built, cached in " + cached.string();
        pruneLutCache(config.lutCache, cached);
    }
    return ok();
}

// A cached LUT is used only when it parses, its CRC and size hold, its header
// is the LUT asked for (the file name is only a key: a file copied or renamed
// under it must not be streamed) and its statistics file is there; anything
// else is a warning and a rebuild.
bool LutManager::loadCached(const std::filesystem::path& file, const calib::Rig& rig, const lut::GridParams& grid,
                             const lut::BuildOptions& options)
{
    std::error_code ec;
    if (!std::filesystem::exists(file, ec))
        return false;
    auto problem = [&](const std::string& kind, std::string what) {
        // Errors of the file readers already start with its name: name it once.
        if (const std::string prefix = file.string() + ": "; what.starts_with(prefix))
            what.erase(0, prefix.size());
        event_(kind, "LUT cache " + file.string() + ": " + what + "; rebuilding it");
        return false;
    };
    // The requested LUT's exact size caps the read (a bigger file cannot be it).
    const std::size_t expectedBytes = lut::LutFormat::headerBytes(rig.cameras.size()) +
                                      std::size_t(grid.width) * std::size_t(grid.height) * std::size_t(options.k) *
                                          lut::LutFormat::kEntryBytes;
    auto bytes = readFileLimited(file.string(), expectedBytes);
    if (!bytes) {
        if (bytes.error().code() == Errc::refused)
            return problem("lut_cache_mismatch",
                           "larger than the " + std::to_string(expectedBytes) + " bytes of the " +
                               std::to_string(grid.width) + "x" + std::to_string(grid.height) + " LUT asked for");
        return problem("lut_cache_corrupt", bytes.error().message());
    }
    auto parsed = lut::parseLut(*bytes, file.string());
    if (!parsed)
        return problem("lut_cache_corrupt", parsed.error().message());
    if (auto differs = lutMismatch(*parsed, rig, grid, options); !differs.empty())
        return problem("lut_cache_mismatch", "its header does not match the LUT asked for: " + differs);
    std::ifstream statsIn(file.string() + ".stats");
    std::string key;
    unsigned long long uncovered = 0;
    if (!(statsIn >> key >> uncovered) || key != "uncovered_pixels")
        return problem("lut_cache_corrupt", "its .stats file is missing or unreadable");
    stats_ = {};
    stats_.uncoveredPixels = uncovered;
    file_ = std::move(*bytes);
    bytes_ = file_.size();
    source_ = "cache " + file.string();
    // Used now: the newest for pruneLutCache, which goes by modification time (the panorama's
    // LUT, read at every start, would otherwise be the first one pruned). Best effort.
    std::error_code touched;
    const auto now = std::filesystem::file_time_type::clock::now();
    std::filesystem::last_write_time(file, now, touched);
    std::filesystem::last_write_time(file.string() + ".stats", now, touched);
    return true;
}

Status LutManager::upload(drivers::StitcherDriver& stitcher, int maxK, unsigned sourceBlack, unsigned sourceBits) const
{
    if (auto s = stitcher.loadLut(file_, unsigned(maxK)); !s)
        return s;
    return stitcher.configureSources({firstSource_.width, firstSource_.height,
                                      drivers::CamrxDriver::minimumStride(firstSource_.width, true), sourceBlack,
                                      sourceBits});
}

Result<lut::Lut> LutManager::parsed() const
{
    if (file_.empty())
        return fail(Errc::refused, "no LUT loaded (streaming not started)");
    return lut::parseLut(file_, "the stitcher's LUT");
}

} // namespace camhead::pipeline
