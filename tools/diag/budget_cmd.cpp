// budget: the DDR bandwidth and DMA memory a board and mode need (camhead_budget), from the
// board file alone: no bring-up, no device opened.
#include "diag.hpp"

#include "camhead/budget/budget.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/lut/lut_mesh.hpp"

#include <cmath>
#include <fstream>
#include <cstdio>
#include <cstdlib>

namespace camhead::diag {

using nlohmann::json;

namespace {

// A decimal number, the whole text (strtod would also take blanks and hexadecimal).
std::optional<double> parseReal(const std::string& text, double min, double max)
{
    if (text.empty() || text.find_first_not_of("0123456789.+-eE") != std::string::npos)
        return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(v) || v < min || v > max)
        return std::nullopt;
    return v;
}

// "WxH" in decimal with each side 1..limit.
std::optional<std::pair<int, int>> parseSize(const std::string& text, std::uint64_t limit)
{
    const auto x = text.find('x');
    if (x == std::string::npos || x == 0 || x + 1 == text.size() ||
        text.find_first_not_of("0123456789", x + 1) != std::string::npos ||
        text.substr(0, x).find_first_not_of("0123456789") != std::string::npos)
        return std::nullopt;
    const auto w = parseNumber(text.substr(0, x), limit);
    const auto h = parseNumber(text.substr(x + 1), limit);
    if (!w || !h || *w == 0 || *h == 0)
        return std::nullopt;
    return std::pair{int(*w), int(*h)};
}

std::string gb(double bytesPerSecond)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.3f", bytesPerSecond / 1e9);
    return text;
}

std::string mib(std::uint64_t bytes)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.1f", double(bytes) / double(1u << 20));
    return text;
}

json reportJson(const budget::Report& r)
{
    json traffic = json::array();
    for (const auto& t : r.traffic)
        traffic.push_back({{"name", t.name}, {"detail", t.detail}, {"bytes_per_frame", t.bytesPerFrame},
                           {"bytes_per_second", t.bytesPerSecond}});
    json memory = json::array();
    for (const auto& m : r.memory)
        memory.push_back({{"name", m.name}, {"count", m.count}, {"bytes", m.bytes}, {"total_bytes", m.total()}});
    json doc = {{"board", r.board},
                {"cameras", r.cameras},
                {"sensor", {{"width", r.sensorWidth}, {"height", r.sensorHeight}}},
                {"fps", r.fps},
                {"panorama", {{"width", r.mode.width}, {"height", r.mode.height}, {"k", r.mode.k}}},
                {"display", r.mode.displayWidth ? json{{"width", r.mode.displayWidth},
                                                      {"height", r.mode.displayHeight},
                                                      {"refresh_hz", r.mode.displayHz}}
                                                : json(nullptr)},
                {"source_read_factor", r.mode.sourceReadFactor},
                {"ring_bytes_per_pixel", r.mode.ringBytesPerPixel ? r.mode.ringBytesPerPixel : 6},
                {"traffic", traffic},
                {"total_bytes_per_second", r.totalBytesPerSecond},
                {"lut_format", r.mode.lutFileBytes ? r.mode.lutFormat : 1},
                {"lut_bytes_per_output_pixel", r.lutBytesPerOutputPixel},
                {"lut_v1_bytes_per_output_pixel", r.lutV1BytesPerOutputPixel},
                {"ddr_bytes_per_output_pixel", r.ddrBytesPerOutputPixel},
                {"memory", memory},
                {"dma_pool_bytes", r.poolBytes},
                {"what_if", r.mode.whatIf()}};
    if (r.ddr) {
        doc["ddr"] = {{"name", r.ddr->name},
                      {"description", r.ddr->description},
                      {"peak_bytes_per_second", r.ddr->peakBytesPerSecond()},
                      {"efficiency", r.mode.ddrEfficiency},
                      {"usable_bytes_per_second", r.usableBytesPerSecond}};
        doc["utilisation"] = r.utilisation;
        doc["fits"] = r.fits;
        doc["max_fps"] = r.maxFps;
    } else {
        doc["ddr"] = nullptr;
    }
    return doc;
}

void printReport(const budget::Report& r)
{
    std::printf("%s: %d cameras of up to %dx%d at %.2f fps, panorama %dx%d K=%d", r.board.c_str(), r.cameras,
                r.sensorWidth, r.sensorHeight, r.fps, r.mode.width, r.mode.height, r.mode.k);
    if (r.mode.displayWidth)
        std::printf(", display %dx%d@%.0f Hz", r.mode.displayWidth, r.mode.displayHeight, r.mode.displayHz);
    std::printf("\n\nDDR traffic                    GB/s   MB/frame  how\n");
    for (const auto& t : r.traffic)
        std::printf("  %-27s %7s %10.2f  %s\n", t.name.c_str(), gb(t.bytesPerSecond).c_str(), t.bytesPerFrame / 1e6,
                    t.detail.c_str());
    std::printf("  %-27s %7s\n", "total", gb(r.totalBytesPerSecond).c_str());
    std::printf("  per output pixel and frame: %.2f B of LUT, %.2f B over all masters but the scan-out\n", r.lutBytesPerOutputPixel,
                r.ddrBytesPerOutputPixel);
    if (r.mode.lutWhatIf())
        std::printf("  LUT format v%d: %.3f B per output pixel against %.2f B in v1 (%.1fx less)\n", r.mode.lutFormat,
                    r.lutBytesPerOutputPixel, r.lutV1BytesPerOutputPixel, r.lutV1BytesPerOutputPixel / r.lutBytesPerOutputPixel);
    // A what-if (--ring-bytes, a v2 --lut) judges a design that does not exist yet: say so on
    // the verdict and the pool, not only on the traffic lines.
    const char* whatIfNote = r.mode.whatIf() ? " (what-if)" : "";
    if (r.ddr)
        std::printf("  %s: peak %s GB/s, usable %s GB/s at %.0f %% efficiency: %.0f %% used, %s; up to %.1f fps "
                    "fit%s\n",
                    std::string(r.ddr->name).c_str(), gb(r.ddr->peakBytesPerSecond()).c_str(),
                    gb(r.usableBytesPerSecond).c_str(), r.mode.ddrEfficiency * 100, r.utilisation * 100,
                    r.fits ? "fits" : "DOES NOT FIT", r.maxFps, whatIfNote);
    else
        std::printf("  no DDR named by the board: give --ddr %s to check a limit\n",
                    board::ddrPresetNames().c_str());
    std::printf("\nDMA memory                  count       MiB each     MiB\n");
    for (const auto& m : r.memory)
        std::printf("  %-25s %5llu %14s %7s\n", m.name.c_str(), static_cast<unsigned long long>(m.count),
                    mib(m.bytes).c_str(), mib(m.total()).c_str());
    std::printf("  u-dma-buf pool (1 MiB aligned)          %10s MiB (%llu bytes)%s\n", mib(r.poolBytes).c_str(),
                static_cast<unsigned long long>(r.poolBytes), whatIfNote);
}

} // namespace

int cmdBudget(const GlobalOptions& options, const Args& args)
{
    if (!args.positional.empty())
        return usageError("budget", "takes no arguments, only options");
    if (options.board.empty() || !options.attach.empty())
        return usageError("budget", "needs --board NAME|PATH (it reads the board file; nothing is opened)");
    budget::Mode mode;
    auto option = [&](const char* name) -> const std::string* {
        auto it = args.options.find(name);
        return it == args.options.end() ? nullptr : &it->second;
    };
    if (const auto* text = option("--size")) {
        const auto size = parseSize(*text, 65535);
        if (!size)
            return usageError("budget", "--size '" + *text + "' is not WxH");
        std::tie(mode.width, mode.height) = *size;
    }
    if (const auto* text = option("--k")) {
        const auto k = text->find_first_not_of("0123456789") == std::string::npos ? parseNumber(*text, 255)
                                                                                 : std::nullopt;
        if (!k || *k == 0)
            return usageError("budget", "--k '" + *text + "' is not a number of contributions from 1");
        mode.k = int(*k);
    }
    if (const auto* text = option("--fps")) {
        const auto fps = parseReal(*text, 0.001, 1000);
        if (!fps)
            return usageError("budget", "--fps '" + *text + "' is not a frame rate in 0.001..1000");
        mode.fps = *fps;
    }
    if (const auto* text = option("--display")) {
        if (*text == "none") {
            mode.displayWidth = mode.displayHeight = 0;
        } else {
            const auto at = text->find('@');
            const auto size = parseSize(text->substr(0, at), 8192);
            const auto hz = at == std::string::npos ? std::optional<double>(60) : parseReal(text->substr(at + 1), 1, 240);
            if (!size || !hz)
                return usageError("budget", "--display '" + *text + "' is not WxH[@HZ] or none");
            std::tie(mode.displayWidth, mode.displayHeight) = *size;
            mode.displayHz = *hz;
        }
    }
    if (const auto* text = option("--ring-bytes")) {
        const auto bytes =
            text->find_first_not_of("0123456789") == std::string::npos ? parseNumber(*text, 8) : std::nullopt;
        if (!bytes || *bytes == 0)
            return usageError("budget", "--ring-bytes '" + *text + "' is not 1..8 bytes per pixel");
        mode.ringBytesPerPixel = int(*bytes);
    }
    if (const auto* text = option("--ddr")) {
        if (text->empty())
            return usageError("budget", "--ddr needs a preset name (" + board::ddrPresetNames() + ")");
        mode.ddr = *text;
    }
    if (const auto* text = option("--ddr-efficiency")) {
        const auto e = parseReal(*text, 0.01, 1);
        if (!e)
            return usageError("budget", "--ddr-efficiency '" + *text + "' is not a fraction in 0.01..1");
        mode.ddrEfficiency = *e;
    }
    if (const auto* file = option("--lut")) {
        // The LUT's own panorama size and K; --size and --k, when given, must agree with it.
        // 512 MiB: twice the largest LUT one stitcher holds (4096 x 2048 x 4 contributions x 8 B).
        if (auto regular = requireRegularFile(*file); !regular) {
            failWith(regular.error());
            return exitUsage;
        }
        // A v2 mesh is small and checked whole; of a v1 file (up to 256 MiB, about what the
        // board running this has) only the header and the size are checked.
        std::vector<std::uint8_t> magic(8);
        std::ifstream(*file, std::ios::binary).read(reinterpret_cast<char*>(magic.data()), std::streamsize(magic.size()));
        int width = 0, height = 0, k = 0;
        mode.lutFormat = lut::lutFileVersion(magic);
        if (mode.lutFormat == 2) {
            auto bytes = readFileLimited(*file, std::size_t(1) << 29);
            if (!bytes) {
                failWith(bytes.error());
                return exitUsage;
            }
            auto mesh = lut::parseMeshLut(*bytes, *file);
            if (!mesh) {
                failWith(mesh.error());
                return exitUsage;
            }
            width = mesh->grid.width, height = mesh->grid.height, k = mesh->k;
            mode.lutFileBytes = bytes->size();
        } else {
            auto v1 = lut::readLutHeaderFile(*file);
            if (!v1) {
                failWith(v1.error());
                return exitUsage;
            }
            width = v1->grid.width, height = v1->grid.height, k = v1->k;
            mode.lutFormat = 1;
            mode.lutFileBytes = std::filesystem::file_size(*file);
        }
        if ((option("--size") && (width != mode.width || height != mode.height)) || (option("--k") && k != mode.k))
            return usageError("budget", "--lut " + *file + " is a " + std::to_string(width) + "x" + std::to_string(height) +
                                            " K=" + std::to_string(k) + " LUT, not the --size/--k given");
        mode.width = width, mode.height = height, mode.k = k;
    }
    auto board = board::loadBoard(options.board, options.bspDir.empty() ? board::defaultBspDir() : std::filesystem::path(options.bspDir));
    if (!board) {
        failWith(board.error());
        return exitUsage;
    }
    const auto* design = regs::findDesign(board->design);
    if (!design) {
        failWith("board " + board->name + ": PL design " + board->design + " is not compiled in");
        return exitUsage;
    }
    auto rig = calib::loadRig(board->rig, calib::RigFormat::camhead);
    if (!rig) {
        failWith(rig.error());
        return exitUsage;
    }
    auto report = budget::compute(*board, *rig, *design, mode);
    if (!report) {
        failWith(report.error());
        return exitUsage;
    }
    if (options.json)
        printJson(reportJson(*report));
    else
        printReport(*report);
    if (!report->fits) {
        noteError(budget::summary(*report));
        return exitFailed;
    }
    return exitOk;
}

} // namespace camhead::diag
