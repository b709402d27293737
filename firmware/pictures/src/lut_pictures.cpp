// Coverage and seam maps of a LUT.
#include "camhead/pictures/lut_pictures.hpp"

#include "camhead/pictures/legend.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <string>
#include <string_view>

namespace camhead::pictures {

namespace {

std::array<double, 3> cameraColourUnit(int camera)
{
    const double hue = std::fmod(camera * 137.508, 360.0) / 60.0;
    const double x = 1 - std::abs(std::fmod(hue, 2.0) - 1);
    const int sector = int(hue);
    const std::array<std::array<double, 3>, 6> table{{{1, x, 0}, {x, 1, 0}, {0, 1, x},
                                                       {0, x, 1}, {x, 0, 1}, {1, 0, x}}};
    auto c = table[std::size_t(sector % 6)];
    for (auto& v : c)
        v = 0.25 + 0.75 * v;
    return c;
}

std::uint8_t toByte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); }

std::string gridName(const lut::Lut& lut)
{
    return std::to_string(lut.grid.width) + "x" + std::to_string(lut.grid.height) + ", K=" + std::to_string(lut.k);
}

// An id that only spells the label again ("cam0", "CAM_0" for "cam 0") is not repeated.
bool sameName(std::string_view id, std::string_view label)
{
    auto squeeze = [](std::string_view text) {
        std::string out;
        for (char c : text)
            if (std::isalnum(static_cast<unsigned char>(c)))
                out += char(std::tolower(static_cast<unsigned char>(c)));
        return out;
    };
    return id.empty() || squeeze(id) == squeeze(label);
}

} // namespace

Rgb cameraColour(int index)
{
    const auto c = cameraColourUnit(index);
    return {toByte(c[0]), toByte(c[1]), toByte(c[2])};
}

Rgb overlapColour(int count)
{
    static constexpr std::array<Rgb, 6> kCounts{
        {{0, 0, 0}, {30, 60, 200}, {40, 170, 60}, {230, 210, 40}, {240, 130, 30}, {220, 30, 30}}};
    return kCounts[std::size_t(std::clamp(count, 0, 5))];
}

image::Image8 coverageImage(const lut::Lut& lut)
{
    image::Image8 im = canvas(lut.grid.width, lut.grid.height, kBlack);
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            std::array<double, 3> mix{};
            for (int slot = 0; slot < lut.k; ++slot) {
                const auto c = lut.at(u, v, slot);
                if (c.empty())
                    continue;
                const auto colour = cameraColourUnit(c.camera);
                for (std::size_t i = 0; i < 3; ++i)
                    mix[i] += c.weightValue() * colour[i];
            }
            setPixel(im, u, v, {toByte(mix[0]), toByte(mix[1]), toByte(mix[2])});
        }
    return im;
}

image::Image8 seamsImage(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap)
{
    image::Image8 im = canvas(lut.grid.width, lut.grid.height, kBlack);
    for (int v = 0; v < lut.grid.height; ++v)
        for (int u = 0; u < lut.grid.width; ++u) {
            const std::size_t pixel = std::size_t(v) * std::size_t(lut.grid.width) + std::size_t(u);
            const int count = overlap.size() > pixel ? overlap[pixel] : 0;
            const auto primary = lut.at(u, v, 0).camera;
            const bool seam = (u + 1 < lut.grid.width && lut.at(u + 1, v, 0).camera != primary) ||
                              (v + 1 < lut.grid.height && lut.at(u, v + 1, 0).camera != primary);
            setPixel(im, u, v, seam ? kSeamColour : overlapColour(count));
        }
    return im;
}

image::Image8 annotatedCoverage(const lut::Lut& lut)
{
    std::vector<LegendEntry> entries;
    for (std::size_t i = 0; i < lut.cameras.size(); ++i) {
        std::string label = "cam " + std::to_string(i);
        if (!sameName(lut.cameras[i].id, label))
            label += " " + lut.cameras[i].id;
        entries.push_back({cameraColour(int(i)), label});
    }
    entries.push_back({kBlack, "none"});
    const auto legended = withLegend(coverageImage(lut), entries, "cameras:");
    return withTitle(legended, "Coverage: cameras per pixel, mixed by blend weight (" + gridName(lut) + ")",
                     textScaleFor(lut.grid.width));
}

image::Image8 annotatedSeams(const lut::Lut& lut, const std::vector<std::uint8_t>& overlap)
{
    std::vector<LegendEntry> entries;
    for (int count = 0; count <= 5; ++count)
        entries.push_back({overlapColour(count), count == 5 ? "5+" : std::to_string(count)});
    entries.push_back({kSeamColour, "seam"});
    const auto legended = withLegend(seamsImage(lut, overlap), entries, "cameras seeing the pixel:");
    return withTitle(legended, "Overlap and seams (" + gridName(lut) + ")", textScaleFor(lut.grid.width));
}

} // namespace camhead::pictures
