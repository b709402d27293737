// The single-board golden stitch of a multi-board head (issue #22, docs/tile-link.md): camera
// frames as camheadd's raw:DIR output wrote them (one or several boards' frame-NNNNNN folders,
// their cameras concatenated in order), stitched through the unpartitioned LUT with the stitcher's
// arithmetic (lut::stitchPartitioned of a one-board partition, proven equal to StitcherModel by
// test_lut_partition). Shared by test_cluster_daemon and the gigaeye_golden measurement.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/partition.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace camhead::test {

struct RawFrames {
    std::vector<std::vector<std::uint8_t>> rgb48; // per camera, RGB48 little-endian, tightly packed
    std::vector<int> width, height;
    std::vector<double> exposureUs;
    lut::StitchParams params;
};

// Appends the cameras of DIR/frame.json (a raw:DIR frame folder) to `into`; every folder must
// agree on bits and black level.
inline Status appendRawFrames(const std::filesystem::path& dir, RawFrames& into)
{
    std::ifstream in(dir / "frame.json");
    if (!in)
        return fail(Errc::not_found, (dir / "frame.json").string() + ": cannot read");
    const auto doc = nlohmann::json::parse(in, nullptr, false);
    if (doc.is_discarded() || !doc.contains("cameras") || !doc.contains("bits") || !doc.contains("black"))
        return fail(Errc::parse, (dir / "frame.json").string() + ": not a camhead-raw-frames document");
    const unsigned shift = doc.value("sample_shift", 0u);
    const int bits = doc["bits"].get<int>();
    const auto black = doc["black"].get<std::uint32_t>();
    if (!into.rgb48.empty() && (bits != into.params.bits || black != into.params.black))
        return fail(Errc::invalid_argument, dir.string() + ": bits/black differ from the other boards'");
    into.params.bits = bits;
    into.params.black = black;
    for (const auto& cam : doc["cameras"]) {
        auto image = image::readPng16(dir / cam["file"].get<std::string>());
        if (!image)
            return fail(image.error());
        std::vector<std::uint8_t> rgb48(image->samples.size() * 2);
        for (std::size_t i = 0; i < image->samples.size(); ++i) {
            const auto code = static_cast<std::uint16_t>(image->samples[i] >> shift);
            rgb48[2 * i] = static_cast<std::uint8_t>(code);
            rgb48[2 * i + 1] = static_cast<std::uint8_t>(code >> 8);
        }
        into.rgb48.push_back(std::move(rgb48));
        into.width.push_back(image->width);
        into.height.push_back(image->height);
        into.exposureUs.push_back(cam.value("exposure_us", 0.0));
    }
    return ok();
}

// The panorama (RGB888, row-major) a single board stitching `lut` makes of these frames.
inline Result<std::vector<std::uint8_t>> goldenSingleBoard(const lut::Lut& lut, const RawFrames& raw)
{
    if (raw.rgb48.size() != lut.cameras.size())
        return fail(Errc::invalid_argument, std::to_string(raw.rgb48.size()) + " camera frames for a LUT of " +
                                                std::to_string(lut.cameras.size()) + " cameras");
    auto single = lut::partitionLut(lut, lut::contiguousAssignment(int(lut.cameras.size()), 1));
    if (!single)
        return fail(single.error());
    std::vector<lut::SourceFrame> frames;
    for (std::size_t c = 0; c < raw.rgb48.size(); ++c)
        frames.push_back({raw.width[c], raw.height[c], std::uint32_t(raw.width[c] * 6), raw.rgb48[c]});
    return lut::stitchPartitioned(*single, frames, raw.params);
}

} // namespace camhead::test
