// Flow colour-wheel and magnitude pictures with their keys.
#include "camhead/pictures/flow_pictures.hpp"

#include "camhead/flow/flow_viz.hpp"
#include "camhead/pictures/font.hpp"
#include "camhead/pictures/legend.hpp"
#include "camhead/pictures/ticks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace camhead::pictures {

namespace {

// The maximum colourWheel and magnitudeImage use for `maxMagnitude`.
float effectiveMaximum(const flow::FlowField& flow, float maxMagnitude)
{
    return maxMagnitude > 0.0f ? maxMagnitude : std::max(largestFlowMagnitude(flow), 1e-6f);
}

// Two significant digits (3.24 -> "3.2", 12.7 -> "13", 0.0421 -> "0.042").
std::string shortNumber(double v)
{
    if (!(v > 0))
        return tickLabel(v, 1);
    return tickLabel(v, std::pow(10.0, std::floor(std::log10(v)) - 1));
}

// The key: a diameter x diameter disc of flow vectors up to `maximum` at its edge, drawn
// by colourWheel itself so the key cannot drift from the picture's mapping.
image::Image8 wheelDisc(int diameter, float maximum)
{
    const float radius = float(diameter) / 2.0f;
    flow::FlowField disc;
    disc.u = flow::Plane<float>(diameter, diameter);
    disc.v = flow::Plane<float>(diameter, diameter);
    for (int y = 0; y < diameter; ++y)
        for (int x = 0; x < diameter; ++x) {
            const float dx = (float(x) + 0.5f - radius) / radius, dy = (float(y) + 0.5f - radius) / radius;
            disc.u.at(x, y) = dx * maximum;
            disc.v.at(x, y) = dy * maximum;
        }
    image::Image8 im = flow::colourWheel(disc, maximum);
    for (int y = 0; y < diameter; ++y)
        for (int x = 0; x < diameter; ++x) {
            const float dx = float(x) + 0.5f - radius, dy = float(y) + 0.5f - radius;
            if (dx * dx + dy * dy > radius * radius)
                setPixel(im, x, y, kWhite);
        }
    return im;
}

} // namespace

float largestFlowMagnitude(const flow::FlowField& flow)
{
    float m = 0.0f;
    for (std::size_t i = 0; i < flow.u.data.size() && i < flow.v.data.size(); ++i) {
        const float r = std::hypot(flow.u.data[i], flow.v.data[i]);
        if (std::isfinite(r))
            m = std::max(m, r);
    }
    return m;
}

image::Image8 annotatedColourWheel(const flow::FlowField& flow, float maxMagnitude)
{
    const float maximum = effectiveMaximum(flow, maxMagnitude);
    const image::Image8 picture = flow::colourWheel(flow, maximum);
    const int s = textScaleFor(picture.width), pad = 6 * s;
    const int diameter = 4 * kLineAdvance * s;
    const std::string lines = "flow key: hue = direction, saturation = length\n"
                              "disc edge = max " + shortNumber(maximum) + " px/frame\n"
                              "x right, y down; beyond max: darker";
    const int textX = pad + diameter + 8 * s;
    image::Image8 strip = canvas(std::max(picture.width, textX + textWidth(lines, s) + pad), diameter + 2 * pad);
    blit(strip, wheelDisc(diameter, maximum), pad, pad);
    drawText(strip, textX, pad + (diameter - textHeight(lines, s)) / 2, lines, kInk, s);
    const std::array<image::Image8, 2> parts{picture, strip};
    return stackVertically(parts);
}

image::Image8 annotatedMagnitude(const flow::FlowField& flow, float maxMagnitude)
{
    const float maximum = effectiveMaximum(flow, maxMagnitude);
    ColourBar bar{{kBlack, kWhite}, 0.0, double(maximum), "|flow|", "px/frame"};
    return withColourBar(flow::magnitudeImage(flow, maximum), bar);
}

} // namespace camhead::pictures
