// Rectangles, lines, copies and stacks on RGB images.
#include "camhead/pictures/draw.hpp"

#include <algorithm>
#include <cmath>

namespace camhead::pictures {

image::Image8 canvas(int width, int height, Rgb fill)
{
    image::Image8 im{std::max(width, 0), std::max(height, 0), 3, {}};
    im.samples.resize(std::size_t(im.width) * std::size_t(im.height) * 3);
    for (std::size_t i = 0; i < im.samples.size(); i += 3) {
        im.samples[i] = fill.r;
        im.samples[i + 1] = fill.g;
        im.samples[i + 2] = fill.b;
    }
    return im;
}

Rgb pixel(const image::Image8& im, int x, int y)
{
    const std::uint8_t* p = &im.samples[(std::size_t(y) * std::size_t(im.width) + std::size_t(x)) * 3];
    return {p[0], p[1], p[2]};
}

void setPixel(image::Image8& im, int x, int y, Rgb colour)
{
    if (x < 0 || y < 0 || x >= im.width || y >= im.height)
        return;
    std::uint8_t* p = &im.samples[(std::size_t(y) * std::size_t(im.width) + std::size_t(x)) * 3];
    p[0] = colour.r;
    p[1] = colour.g;
    p[2] = colour.b;
}

void fillRect(image::Image8& im, int x, int y, int w, int h, Rgb colour)
{
    const int x0 = std::max(x, 0), x1 = std::min(x + w, im.width);
    const int y0 = std::max(y, 0), y1 = std::min(y + h, im.height);
    for (int yy = y0; yy < y1; ++yy)
        for (int xx = x0; xx < x1; ++xx)
            setPixel(im, xx, yy, colour);
}

void strokeRect(image::Image8& im, int x, int y, int w, int h, Rgb colour)
{
    fillRect(im, x, y, w, 1, colour);
    fillRect(im, x, y + h - 1, w, 1, colour);
    fillRect(im, x, y, 1, h, colour);
    fillRect(im, x + w - 1, y, 1, h, colour);
}

void drawLine(image::Image8& im, double x0, double y0, double x1, double y1, Rgb colour,
              int thickness, Rect clip)
{
    if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1))
        return;
    const double length = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
    // Lines far outside the image (a huge value on a chart) are not walked pixel by pixel.
    if (length > 1e6)
        return;
    const int steps = std::max(1, int(std::ceil(length)));
    const int lo = -(thickness - 1) / 2, hi = thickness / 2;
    for (int i = 0; i <= steps; ++i) {
        const double t = double(i) / steps;
        const int cx = int(std::lround(x0 + (x1 - x0) * t));
        const int cy = int(std::lround(y0 + (y1 - y0) * t));
        for (int dy = lo; dy <= hi; ++dy)
            for (int dx = lo; dx <= hi; ++dx)
                if (clip.w <= 0 || clip.contains(cx + dx, cy + dy))
                    setPixel(im, cx + dx, cy + dy, colour);
    }
}

image::Image8 toRgb(const image::Image8& im)
{
    if (im.channels == 3)
        return im;
    image::Image8 out = canvas(im.width, im.height);
    for (std::size_t i = 0; i < std::size_t(im.width) * std::size_t(im.height); ++i)
        out.samples[i * 3] = out.samples[i * 3 + 1] = out.samples[i * 3 + 2] = im.samples[i];
    return out;
}

void blit(image::Image8& dst, const image::Image8& src, int x, int y)
{
    const int step = src.channels == 3 ? 3 : 1;
    for (int sy = std::max(0, -y); sy < src.height && y + sy < dst.height; ++sy)
        for (int sx = std::max(0, -x); sx < src.width && x + sx < dst.width; ++sx) {
            const std::uint8_t* p =
                &src.samples[(std::size_t(sy) * std::size_t(src.width) + std::size_t(sx)) * std::size_t(step)];
            setPixel(dst, x + sx, y + sy, step == 3 ? Rgb{p[0], p[1], p[2]} : Rgb{p[0], p[0], p[0]});
        }
}

image::Image8 stackVertically(std::span<const image::Image8> parts, Rgb fill)
{
    int width = 0, height = 0;
    for (const auto& part : parts) {
        width = std::max(width, part.width);
        height += part.height;
    }
    image::Image8 out = canvas(width, height, fill);
    int y = 0;
    for (const auto& part : parts) {
        blit(out, part, 0, y);
        y += part.height;
    }
    return out;
}

int textScaleFor(int width) { return width < 800 ? 1 : width < 2400 ? 2 : 3; }

} // namespace camhead::pictures
