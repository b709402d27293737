// UVC gadget over configfs (Documentation/usb/gadget_uvc.rst) and the USB link bandwidth check.
#include "camhead/output/uvc.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <unistd.h>

namespace camhead::output {

namespace fs = std::filesystem;

std::uint64_t uvcLinkBytesPerSecond(const UvcGadgetConfig& config)
{
    const std::uint64_t microframes = 8000;
    if (config.speed == UsbSpeed::high)
        return microframes * std::min<std::uint32_t>(config.maxPacket, 3072);
    return microframes * std::min<std::uint32_t>(config.maxPacket, 3072) *
           (std::min<std::uint32_t>(config.maxBurst, 15) + 1);
}

std::uint64_t uvcFrameBytes(UvcFormat format, int width, int height)
{
    const std::uint64_t yuyv = 2ull * static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
    return format == UvcFormat::yuyv ? yuyv : yuyv / 4;
}

namespace {

const char* formatName(UvcFormat format) { return format == UvcFormat::yuyv ? "YUYV" : "MJPEG"; }

std::uint64_t rate(UvcFormat format, int width, int height, std::uint32_t interval)
{
    return uvcFrameBytes(format, width, height) * 10'000'000ull / std::max<std::uint32_t>(interval, 1);
}

std::string describe(UvcFormat format, int width, int height, std::uint32_t interval)
{
    char text[96];
    std::snprintf(text, sizeof text, "%s %dx%d at %.2f fps", formatName(format), width, height,
                  1e7 / std::max<std::uint32_t>(interval, 1));
    return text;
}

} // namespace

Result<UvcStreamChoice> checkUvcBandwidth(const UvcGadgetConfig& config, UvcFormat format,
                                          int width, int height, std::uint32_t interval,
                                          bool downsize)
{
    const std::uint64_t link = uvcLinkBytesPerSecond(config);
    const std::uint64_t need = rate(format, width, height, interval);
    if (need <= link)
        return UvcStreamChoice{format, width, height, interval, {}};
    const std::string what = describe(format, width, height, interval) + " needs " +
                             std::to_string(need / 1000) + " kB/s, the USB " +
                             (config.speed == UsbSpeed::high ? "high-speed" : "SuperSpeed") +
                             " isochronous endpoint carries " + std::to_string(link / 1000) +
                             " kB/s";
    if (!downsize)
        return fail(Errc::refused, "uvc: " + what);
    std::optional<UvcStreamChoice> best;
    for (const auto& desc : config.formats) {
        if (desc.format != format)
            continue;
        for (const auto& frame : desc.frames)
            for (auto candidate : frame.intervals) {
                if (rate(format, frame.width, frame.height, candidate) > link)
                    continue;
                const auto area = static_cast<long long>(frame.width) * frame.height;
                const bool better =
                    !best || area > static_cast<long long>(best->width) * best->height ||
                    (area == static_cast<long long>(best->width) * best->height &&
                     candidate < best->interval);
                if (better)
                    best = UvcStreamChoice{format, frame.width, frame.height, candidate, {}};
            }
    }
    if (!best)
        return fail(Errc::refused, "uvc: " + what + ", and no configured " + formatName(format) +
                                       " frame size fits");
    best->note = "uvc: " + what + "; streaming " +
                 describe(format, best->width, best->height, best->interval) + " instead";
    return *best;
}

namespace {

Status makeDir(const fs::path& path)
{
    std::error_code ec;
    if (fs::is_directory(path, ec))
        return ok();
    if (!fs::create_directory(path, ec) || ec)
        return fail(Errc::io, path.string() + ": cannot create configfs directory (" +
                                  (ec ? ec.message() : std::string("exists as a file")) + ")");
    return ok();
}

Status writeAttr(const fs::path& path, const std::string& value)
{
    std::ofstream out(path);
    if (!out)
        return fail(Errc::io, path.string() + ": cannot open configfs attribute (" +
                                  std::strerror(errno) + ")");
    out << value << "\n";
    out.close();
    if (!out)
        return fail(Errc::io, path.string() + ": the kernel refused \"" + value + "\"");
    return ok();
}

Status makeLink(const fs::path& target, const fs::path& link)
{
    std::error_code ec;
    if (fs::is_symlink(link, ec))
        return ok();
    fs::create_directory_symlink(target, link, ec);
    if (ec)
        return fail(Errc::io, link.string() + ": cannot link to " + target.string() + " (" +
                                  ec.message() + ")");
    return ok();
}

std::string hex4(std::uint16_t v)
{
    char text[8];
    std::snprintf(text, sizeof text, "0x%04x", v);
    return text;
}

} // namespace

Status setupUvcGadget(const fs::path& root, const UvcGadgetConfig& config)
{
    if (config.formats.empty())
        return fail(Errc::invalid_argument, "uvc gadget " + config.name + ": no formats configured");
    const fs::path gadget = root / "usb_gadget" / config.name;
    const fs::path function = gadget / "functions" / "uvc.0";
    const fs::path configDir = gadget / "configs" / "c.1";
    Status s = makeDir(root / "usb_gadget");
    auto run = [&s](auto&& step) {
        if (s)
            s = step();
    };
    run([&] { return makeDir(gadget); });
    run([&] { return writeAttr(gadget / "idVendor", hex4(config.idVendor)); });
    run([&] { return writeAttr(gadget / "idProduct", hex4(config.idProduct)); });
    run([&] { return makeDir(gadget / "strings"); });
    run([&] { return makeDir(gadget / "strings" / "0x409"); });
    run([&] { return writeAttr(gadget / "strings" / "0x409" / "manufacturer", config.manufacturer); });
    run([&] { return writeAttr(gadget / "strings" / "0x409" / "product", config.product); });
    run([&] { return writeAttr(gadget / "strings" / "0x409" / "serialnumber", config.serial); });
    run([&] { return makeDir(gadget / "configs"); });
    run([&] { return makeDir(configDir); });
    run([&] { return makeDir(configDir / "strings"); });
    run([&] { return makeDir(configDir / "strings" / "0x409"); });
    run([&] { return writeAttr(configDir / "strings" / "0x409" / "configuration", "UVC"); });
    run([&] { return makeDir(gadget / "functions"); });
    run([&] { return makeDir(function); });
    // Control interface: header linked into the fs and ss class descriptors.
    for (const char* dir : {"control", "control/header", "control/header/h", "control/class",
                            "control/class/fs", "control/class/ss"})
        run([&] { return makeDir(function / dir); });
    run([&] { return makeLink(function / "control/header/h", function / "control/class/fs/h"); });
    run([&] { return makeLink(function / "control/header/h", function / "control/class/ss/h"); });
    // Streaming interface: formats and frames, one header linking them.
    for (const char* dir : {"streaming", "streaming/header", "streaming/header/h",
                            "streaming/class", "streaming/class/fs", "streaming/class/hs",
                            "streaming/class/ss"})
        run([&] { return makeDir(function / dir); });
    for (const auto& format : config.formats) {
        const bool yuyv = format.format == UvcFormat::yuyv;
        const fs::path kind = function / "streaming" / (yuyv ? "uncompressed" : "mjpeg");
        const fs::path fmt = kind / (yuyv ? "u" : "m");
        run([&] { return makeDir(kind); });
        run([&] { return makeDir(fmt); });
        for (const auto& frame : format.frames) {
            const fs::path dir = fmt / (std::to_string(frame.height) + "p" +
                                        (frame.width * 9 == frame.height * 16
                                             ? std::string()
                                             : "-" + std::to_string(frame.width)));
            std::string intervals;
            for (auto i : frame.intervals)
                intervals += std::to_string(i) + "\n";
            if (!intervals.empty())
                intervals.pop_back();
            run([&] { return makeDir(dir); });
            run([&] { return writeAttr(dir / "wWidth", std::to_string(frame.width)); });
            run([&] { return writeAttr(dir / "wHeight", std::to_string(frame.height)); });
            run([&] {
                return writeAttr(dir / "dwMaxVideoFrameBufferSize",
                                 std::to_string(uvcFrameBytes(format.format, frame.width, frame.height)));
            });
            run([&] { return writeAttr(dir / "dwFrameInterval", intervals); });
            if (!frame.intervals.empty())
                run([&] {
                    return writeAttr(dir / "dwDefaultFrameInterval",
                                     std::to_string(frame.intervals.front()));
                });
        }
        run([&] { return makeLink(fmt, function / "streaming/header/h" / (yuyv ? "u" : "m")); });
    }
    for (const char* cls : {"fs", "hs", "ss"})
        run([&] {
            return makeLink(function / "streaming/header/h", function / "streaming/class" / cls / "h");
        });
    run([&] { return writeAttr(function / "streaming_maxpacket", std::to_string(config.maxPacket)); });
    run([&] { return writeAttr(function / "streaming_maxburst", std::to_string(config.maxBurst)); });
    run([&] { return makeLink(function, configDir / "uvc.0"); });
    if (!config.udc.empty())
        run([&] { return writeAttr(gadget / "UDC", config.udc); });
    if (!s)
        return fail(s.error().context("uvc gadget " + config.name));
    return ok();
}

Status teardownUvcGadget(const fs::path& root, const std::string& name, bool removeAttributeFiles)
{
    const fs::path gadget = root / "usb_gadget" / name;
    std::error_code ec;
    if (!fs::exists(gadget, ec))
        return fail(Errc::not_found, gadget.string() + ": no such gadget");
    if (fs::exists(gadget / "UDC", ec))
        if (auto s = writeAttr(gadget / "UDC", ""); !s)
            return s;
    // Deepest first: symlinks are unlinked, directories removed (configfs
    // drops their attributes itself; a fake tree needs them deleted).
    std::vector<fs::path> entries;
    for (auto it = fs::recursive_directory_iterator(gadget, ec); !ec && it != fs::end(it);
         it.increment(ec))
        entries.push_back(it->path());
    if (ec)
        return fail(Errc::io, gadget.string() + ": cannot walk the gadget (" + ec.message() + ")");
    std::sort(entries.begin(), entries.end(), [](const fs::path& a, const fs::path& b) {
        return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
    });
    // Links go before any directory, like the kernel requires.
    std::stable_partition(entries.begin(), entries.end(),
                          [](const fs::path& p) { return fs::is_symlink(p); });
    entries.push_back(gadget);
    for (const auto& path : entries) {
        const bool link = fs::is_symlink(path, ec);
        const bool dir = !link && fs::is_directory(path, ec);
        if (!link && !dir && !removeAttributeFiles)
            continue; // an attribute: configfs removes it with its directory
        if (::unlink(path.c_str()) != 0 && (dir ? ::rmdir(path.c_str()) : -1) != 0)
            return fail(Errc::io, path.string() + ": cannot remove (" + std::strerror(errno) + ")");
    }
    return ok();
}

} // namespace camhead::output
