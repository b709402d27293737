#include "raw_frames.hpp"

#include "cli.hpp"

#include "camhead/base/json.hpp"
#include "camhead/base/file_io.hpp"
#include "camhead/image/image.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

namespace camhead::calibcli {

namespace {

// The PNG's bit depth and colour type, read from its IHDR before decoding.
Result<std::pair<int, int>> pngKind(const std::string& path)
{
    auto head = readFileLimited(path, std::size_t(256) << 20);
    if (!head)
        return fail(head.error());
    static constexpr std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const auto& b = *head;
    if (b.size() < 29 || !std::equal(std::begin(signature), std::end(signature), b.begin()) ||
        std::string(b.begin() + 12, b.begin() + 16) != "IHDR")
        return fail(Errc::parse, path + ": not a PNG file");
    return std::pair{int(b[24]), int(b[25])};
}

std::optional<unsigned> unsignedField(const nlohmann::json& j, const char* key, unsigned max)
{
    if (!j.is_object() || !j.contains(key) || !j[key].is_number_unsigned() || j[key].get<std::uint64_t>() > max)
        return std::nullopt;
    return unsigned(j[key].get<std::uint64_t>());
}

double numberField(const nlohmann::json& j, const char* key)
{
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
}

} // namespace

int rawFramesExitStatus(const Error& error)
{
    return error.code() == Errc::invalid_argument || error.code() == Errc::not_found ? kExitUsage : kExitFailure;
}

Result<RawFrames> loadRawFrames(const std::string& dir, std::size_t rigCameras)
{
    const std::string manifest = dir + "/frame.json";
    auto text = readTextFileLimited(manifest);
    if (!text)
        return fail(text.error());
    auto parsed = parseJsonDocument(*text, manifest);
    if (!parsed)
        return fail(Errc::invalid_argument, parsed.error().message());
    const auto& doc = *parsed;
    auto bad = [&](const std::string& why) { return fail(Errc::invalid_argument, manifest + ": " + why); };
    if (!doc.is_object() || !doc.contains("format") || !doc["format"].is_string() ||
        doc["format"].get<std::string>() != "camhead-raw-frames" || !doc.contains("version") ||
        !doc["version"].is_number_unsigned() || doc["version"].get<std::uint64_t>() != 1 ||
        !doc.contains("cameras") || !doc["cameras"].is_array())
        return bad("not a camhead-raw-frames version 1 file of camheadd --output raw");
    if (doc["cameras"].empty())
        return bad("lists no camera");
    const auto bits = unsignedField(doc, "bits", 16), shift = unsignedField(doc, "sample_shift", 15),
               black = unsignedField(doc, "black", 65535);
    if (!bits || !shift || !black || *bits < 8 || *bits + *shift > 16 || *black >= (1u << *bits))
        return bad("\"bits\", \"sample_shift\" or \"black\" is missing or out of range");
    RawFrames frames;
    frames.dir = dir;
    frames.bits = *bits;
    frames.black = *black;
    frames.white = (1u << *bits) - 1;
    if (doc.contains("frame") && doc["frame"].is_number_unsigned())
        frames.frame = doc["frame"].get<std::uint64_t>();
    std::vector<bool> seen(rigCameras, false);
    for (const auto& entry : doc["cameras"]) {
        const auto slot = unsignedField(entry, "slot", 4095);
        if (!slot || !entry.contains("file") || !entry["file"].is_string())
            return bad("a camera entry without \"slot\" or \"file\"");
        if (*slot >= rigCameras)
            return bad("camera slot " + std::to_string(*slot) + " is not in the rig (" + std::to_string(rigCameras) +
                       " cameras)");
        if (seen[*slot])
            return bad("camera slot " + std::to_string(*slot) + " is listed twice");
        seen[*slot] = true;
        RawCameraFrame camera;
        camera.slot = *slot;
        camera.file = entry["file"].get<std::string>();
        if (camera.file.empty() || camera.file.find('/') != std::string::npos || camera.file.front() == '.')
            return bad("camera file \"" + camera.file + "\" is not a plain file name");
        // Only what raw: writes: 16-bit RGB. libpng would turn an 8-bit sRGB file into linear
        // 16-bit samples that are no sensor codes, and composite RGBA over its alpha.
        const std::string path = dir + "/" + camera.file;
        if (auto kind = pngKind(path); !kind)
            return fail(kind.error());
        else if (kind->first != 16 || kind->second != 2)
            return fail(Errc::parse, path + ": bit depth " + std::to_string(kind->first) + ", colour type " +
                                         std::to_string(kind->second) +
                                         "; camheadd --output raw writes 16-bit RGB (type 2)");
        auto png = image::readPng16(path);
        if (!png)
            return fail(png.error());
        if (png->channels != 3)
            return fail(Errc::parse, path + ": not an RGB image");
        if (entry.contains("width") && entry.contains("height") &&
            (entry["width"] != png->width || entry["height"] != png->height))
            return bad("camera slot " + std::to_string(*slot) + ": frame.json says " + entry["width"].dump() + "x" +
                       entry["height"].dump() + ", " + camera.file + " is " + std::to_string(png->width) + "x" +
                       std::to_string(png->height));
        camera.width = png->width;
        camera.height = png->height;
        camera.rgb = std::move(png->samples);
        for (auto& v : camera.rgb)
            v = static_cast<std::uint16_t>(v >> *shift);
        camera.exposureUs = numberField(entry, "exposure_us");
        camera.gain = numberField(entry, "gain");
        frames.cameras.push_back(std::move(camera));
    }
    return frames;
}

calib::RigCapture greyCapture(const RawFrames& frames, std::size_t cameras)
{
    calib::RigCapture capture(cameras);
    const double range = double(frames.white) - double(frames.black);
    for (const auto& f : frames.cameras) {
        calib::GreyImage& g = capture[f.slot];
        g.width = f.width;
        g.height = f.height;
        g.pixels.resize(std::size_t(f.width) * std::size_t(f.height));
        for (std::size_t i = 0; i < g.pixels.size(); ++i) {
            const double v = (f.rgb[3 * i] + 2.0 * f.rgb[3 * i + 1] + f.rgb[3 * i + 2]) / 4 - frames.black;
            g.pixels[i] = std::uint8_t(std::lround(255 * std::sqrt(std::clamp(v / range, 0.0, 1.0))));
        }
    }
    return capture;
}

} // namespace camhead::calibcli
