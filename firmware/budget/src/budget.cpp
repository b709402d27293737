// DDR budget: traffic per DMA master and DMA memory of a board and mode.
#include "camhead/budget/budget.hpp"

#include "camhead/drivers/camrx.hpp"
#include "camhead/drivers/imx219.hpp"
#include "camhead/drivers/scanout.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/lut/lut_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace camhead::budget {

namespace {

std::uint64_t alignUp(std::uint64_t value, std::uint64_t alignment)
{
    return (value + alignment - 1) / alignment * alignment;
}

std::string number(double value, int decimals)
{
    char text[64];
    std::snprintf(text, sizeof text, "%.*f", decimals, value);
    return text;
}

Status checkMode(const regs::Design& design, const Mode& mode)
{
    auto bad = [](const std::string& what) { return fail(Errc::invalid_argument, "budget: " + what); };
    const auto maxWidth = design.capability("max_out_width").value_or(65535);
    const auto maxHeight = design.capability("max_out_height").value_or(65535);
    const auto maxK = design.capability("max_contributions").value_or(1);
    if (mode.width < 1 || mode.height < 1 || std::uint32_t(mode.width) > maxWidth ||
        std::uint32_t(mode.height) > maxHeight)
        return bad("panorama " + std::to_string(mode.width) + "x" + std::to_string(mode.height) +
                   " is outside design " + std::string(design.name) + "'s 1x1.." + std::to_string(maxWidth) +
                   "x" + std::to_string(maxHeight));
    if (mode.k < 1 || std::uint32_t(mode.k) > maxK)
        return bad("K=" + std::to_string(mode.k) + " is outside 1.." + std::to_string(maxK));
    if (!(mode.fps >= 0) || !std::isfinite(mode.fps) || mode.fps > 1000)
        return bad("frame rate " + number(mode.fps, 3) + " is not in 0..1000 fps (0: the sensors')");
    if ((mode.displayWidth == 0) != (mode.displayHeight == 0) || mode.displayWidth < 0 ||
        mode.displayHeight < 0 || mode.displayWidth > 8192 || mode.displayHeight > 8192)
        return bad("display " + std::to_string(mode.displayWidth) + "x" + std::to_string(mode.displayHeight) +
                   " is not 0x0 (none) or up to 8192x8192");
    if (mode.displayWidth > 0 && !(mode.displayHz > 0 && mode.displayHz <= 240))
        return bad("display refresh " + number(mode.displayHz, 3) + " Hz is not in (0, 240]");
    if (!(mode.sourceReadFactor >= 1 && mode.sourceReadFactor <= 64))
        return bad("source read factor " + number(mode.sourceReadFactor, 3) + " is not in [1, 64]");
    if (mode.ringBytesPerPixel < 0 || mode.ringBytesPerPixel > 8)
        return bad("ring bytes per pixel " + std::to_string(mode.ringBytesPerPixel) + " is not in 0..8 (0: RGB48)");
    if (!(mode.ddrEfficiency > 0 && mode.ddrEfficiency <= 1))
        return bad("DDR efficiency " + number(mode.ddrEfficiency, 3) + " is not in (0, 1]");
    return ok();
}

} // namespace

std::optional<double> sensorFrameRate(const std::string& part)
{
    if (part == "imx219") {
        const drivers::Imx219Mode mode; // the binned mode every board streams
        return drivers::Imx219::pixelRateHz / (double(mode.lineLengthPck) * double(mode.frameLengthLines));
    }
    return std::nullopt;
}

Result<Report> compute(const board::Board& board, const calib::Rig& rig, const regs::Design& design,
                       const Mode& mode)
{
    if (auto s = checkMode(design, mode); !s)
        return fail(s.error());
    // The cameras that stream are the board's sensor slots, each the rig camera of its number
    // (as the streamer pairs them), at most one per receiver of the design.
    if (board.sensors.empty())
        return fail(Errc::invalid_argument, "budget: board " + board.name + " has no sensors");
    const auto receivers = design.capability("cameras").value_or(0);
    if (board.sensors.size() > receivers)
        return fail(Errc::invalid_argument, "budget: board " + board.name + " has " +
                                                std::to_string(board.sensors.size()) + " sensors, design " +
                                                std::string(design.name) + " " + std::to_string(receivers) +
                                                " receivers");
    std::vector<const calib::Camera*> cameras;
    for (const auto& slot : board.sensors) {
        if (slot.slot < 0 || std::size_t(slot.slot) >= rig.cameras.size())
            return fail(Errc::invalid_argument, "budget: sensor slot " + std::to_string(slot.slot) +
                                                    " has no camera in rig " + rig.name + " (" +
                                                    std::to_string(rig.cameras.size()) + " cameras)");
        cameras.push_back(&rig.cameras[std::size_t(slot.slot)]);
    }
    Report report;
    report.board = board.name;
    report.mode = mode;
    report.cameras = int(cameras.size());
    for (const auto* camera : cameras) {
        report.sensorWidth = std::max(report.sensorWidth, camera->width);
        report.sensorHeight = std::max(report.sensorHeight, camera->height);
    }
    // The frame rate: given, or the slowest sensor's (the frame sync waits for every one).
    report.fps = mode.fps;
    if (report.fps == 0) {
        for (const auto& slot : board.sensors) {
            const auto rate = sensorFrameRate(slot.part);
            if (!rate)
                return fail(Errc::invalid_argument, "budget: sensor part " + slot.part + " of slot " +
                                                        std::to_string(slot.slot) +
                                                        " has no known frame timing: give the frame rate");
            report.fps = report.fps == 0 ? *rate : std::min(report.fps, *rate);
        }
    }
    const std::string ddrName = mode.ddr.empty() ? board.memory.ddr : mode.ddr;
    if (!ddrName.empty()) {
        report.ddr = board::findDdrPreset(ddrName);
        if (!report.ddr)
            return fail(Errc::invalid_argument,
                        "budget: unknown DDR \"" + ddrName + "\" (known: " + board::ddrPresetNames() + ")");
    }

    // Memory, as the firmware allocates it. Every camera's receiver writes RGB48 (6 B/px;
    // 2 B/px for monochrome parts, of which no board has one yet) into ring_slots buffers.
    const std::uint64_t slots = design.capability("ring_slots").value_or(3);
    std::map<std::uint64_t, std::uint64_t> ringSizes; // slot bytes -> slots
    double sensorBytesPerFrame = 0;
    const unsigned pixelBytes =
        mode.ringBytesPerPixel ? unsigned(mode.ringBytesPerPixel) : drivers::CamrxDriver::bytesPerPixel(true);
    for (const auto* camera : cameras) {
        const std::uint64_t line = mode.ringBytesPerPixel
                                       ? (std::uint64_t(camera->width) * pixelBytes + 63) / 64 * 64
                                       : drivers::CamrxDriver::minimumStride(camera->width, true);
        ringSizes[line * std::uint64_t(camera->height)] += slots;
        sensorBytesPerFrame += double(camera->width) * camera->height * pixelBytes;
    }
    for (const auto& [bytes, count] : ringSizes)
        report.memory.push_back({"frame rings", count, alignUp(bytes, kPageBytes)});
    const std::uint64_t pixels = std::uint64_t(mode.width) * std::uint64_t(mode.height);
    const std::uint64_t lutV1Bytes =
        lut::LutFormat::headerBytes(cameras.size()) + pixels * std::uint64_t(mode.k) * lut::LutFormat::kEntryBytes;
    const std::uint64_t lutBytes = mode.lutFileBytes ? mode.lutFileBytes : lutV1Bytes;
    const bool lutWhatIf = mode.lutWhatIf();
    // Two LUTs: a rebuilt one is loaded while the old one is still the stitcher's.
    report.memory.push_back({lutWhatIf ? "LUTs (v" + std::to_string(mode.lutFormat) + ", what-if)" : std::string("LUTs"), 2,
                             alignUp(lutBytes, kPageBytes)});
    const std::uint64_t fbBytes =
        std::uint64_t(drivers::StitcherDriver::framebufferStride(mode.width)) * std::uint64_t(mode.height);
    report.memory.push_back(
        {"panorama framebuffers", design.capability("framebuffers").value_or(2), alignUp(fbBytes, kPageBytes)});
    // The HDMI output's framebuffers (HdmiOutput::allocate): XRGB8888 at the scan-out's stride.
    const unsigned displayPixelBytes = drivers::bytesPerPixel(drivers::ScanoutFormat::xrgb8888);
    const std::uint64_t displayStride = drivers::minimumStride(mode.displayWidth, drivers::ScanoutFormat::xrgb8888);
    const std::uint64_t displayBytes = displayStride * std::uint64_t(mode.displayHeight);
    if (displayBytes)
        report.memory.push_back({"display framebuffers", 2, alignUp(displayBytes, kPageBytes)});
    std::uint64_t pool = 0;
    for (const auto& region : report.memory)
        pool += region.total();
    report.poolBytes = alignUp(pool, kPoolAlignment);

    // Traffic per frame of every DMA master (and of the CPU's HDMI composition).
    auto add = [&](std::string name, std::string detail, double bytesPerFrame, double rate) {
        report.traffic.push_back({std::move(name), std::move(detail), bytesPerFrame, bytesPerFrame * rate});
    };
    add("sensor writes",
        std::to_string(report.cameras) + " receivers, " +
            (mode.ringBytesPerPixel ? std::to_string(pixelBytes) + " B/px (what-if)" : std::string("RGB48 (6 B/px)")),
        sensorBytesPerFrame,
        report.fps);
    add("stitcher LUT reads",
        lutWhatIf ? "format v" + std::to_string(mode.lutFormat) + " file, " + std::to_string(mode.lutFileBytes) +
                        " B (what-if: the stitcher reads v1 records today)"
                  : "K=" + std::to_string(mode.k) + " x 8 B per output pixel, header",
        double(lutBytes), report.fps);
    add("stitcher source reads", number(mode.sourceReadFactor, 2) + " x each source byte (source cache)",
        sensorBytesPerFrame * mode.sourceReadFactor, report.fps);
    add("stitcher framebuffer writes", "RGB888 (3 B/px)", double(pixels) * 3, report.fps);
    if (displayBytes) {
        const double displayPixels = double(mode.displayWidth) * mode.displayHeight;
        // The HDMI output composes each new panorama onto a display framebuffer on the CPU.
        add("HDMI composition (CPU)", "panorama read, XRGB8888 display write",
            double(pixels) * 3 + displayPixels * displayPixelBytes, report.fps);
        add("scan-out reads", std::to_string(mode.displayWidth) + "x" + std::to_string(mode.displayHeight) + "@" +
                                  number(mode.displayHz, 0) + " Hz, XRGB8888",
            displayPixels * displayPixelBytes, mode.displayHz);
    }
    double perFrame = 0, fixed = 0; // fixed: traffic that does not scale with the frame rate
    for (const auto& t : report.traffic) {
        report.totalBytesPerSecond += t.bytesPerSecond;
        if (t.name == "scan-out reads")
            fixed += t.bytesPerSecond;
        else
            perFrame += t.bytesPerFrame;
    }
    report.lutBytesPerOutputPixel = double(lutBytes) / double(pixels);
    report.lutV1BytesPerOutputPixel = double(lutV1Bytes) / double(pixels);
    report.ddrBytesPerOutputPixel = perFrame / double(pixels);
    if (report.ddr) {
        report.usableBytesPerSecond = report.ddr->peakBytesPerSecond() * mode.ddrEfficiency;
        report.utilisation = report.totalBytesPerSecond / report.usableBytesPerSecond;
        report.fits = report.utilisation <= 1.0;
        report.maxFps = std::max(0.0, (report.usableBytesPerSecond - fixed) / perFrame);
    }
    return report;
}

std::string summary(const Report& r)
{
    std::string text = "budget: " + r.board + " at " + std::to_string(r.mode.width) + "x" +
                       std::to_string(r.mode.height) + " K=" + std::to_string(r.mode.k) + ", " +
                       number(r.fps, 1) + " fps moves " + number(r.totalBytesPerSecond / 1e9, 2) + " GB/s";
    if (!r.ddr)
        return text + " (no DDR named: no limit checked)";
    return text + " of " + std::string(r.ddr->name) + "'s usable " + number(r.usableBytesPerSecond / 1e9, 2) +
           " GB/s (" + number(r.utilisation * 100, 0) + " %" + (r.fits ? ", fits" : ", does not fit") +
           "; up to " + number(r.maxFps, 1) + " fps fit)";
}

} // namespace camhead::budget
