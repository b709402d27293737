// Display layout: aspect-preserving fit, multi-view tiles, bilinear blits and rectilinear ROI views.
#include "camhead/output/layout.hpp"

#include <algorithm>
#include <cmath>

namespace camhead::output {

FitPlan planFit(int sw, int sh, int dw, int dh, FitMode mode)
{
    FitPlan plan{{0, 0, sw, sh}, {0, 0, dw, dh}};
    if (sw <= 0 || sh <= 0 || dw <= 0 || dh <= 0)
        return plan;
    // Compare aspect ratios exactly: sw/sh against dw/dh.
    const long long lhs = static_cast<long long>(sw) * dh;
    const long long rhs = static_cast<long long>(dw) * sh;
    if (mode == FitMode::letterbox) {
        if (lhs > rhs) { // source wider: bands top and bottom
            const int h = static_cast<int>(static_cast<long long>(dw) * sh / sw);
            plan.destination = {0, (dh - h) / 2, dw, h};
        } else if (lhs < rhs) { // source taller: bands left and right
            const int w = static_cast<int>(static_cast<long long>(dh) * sw / sh);
            plan.destination = {(dw - w) / 2, 0, w, dh};
        }
    } else {
        if (lhs > rhs) { // cut the sides
            const int w = static_cast<int>(static_cast<long long>(sh) * dw / dh);
            plan.source = {(sw - w) / 2, 0, w, sh};
        } else if (lhs < rhs) { // cut top and bottom
            const int h = static_cast<int>(static_cast<long long>(sw) * dh / dw);
            plan.source = {0, (sh - h) / 2, sw, h};
        }
    }
    return plan;
}

MultiViewLayout planMultiView(int pw, int ph, int dw, int dh, std::size_t viewCount)
{
    MultiViewLayout layout;
    if (viewCount == 0) {
        layout.panorama = planFit(pw, ph, dw, dh, FitMode::letterbox).destination;
        return layout;
    }
    const int top = dh / 2;
    const auto fitted = planFit(pw, ph, dw, top, FitMode::letterbox).destination;
    layout.panorama = fitted;
    const int tileWidth = dw / static_cast<int>(viewCount);
    for (std::size_t i = 0; i < viewCount; ++i)
        layout.views.push_back({static_cast<int>(i) * tileWidth, top, tileWidth, dh - top});
    return layout;
}

void clear(Framebuffer& fb) { std::fill(fb.bytes.begin(), fb.bytes.end(), std::uint8_t{0}); }

namespace {

void putPixel(Framebuffer& fb, int x, int y, const float rgb[3])
{
    std::uint8_t* p = fb.bytes.data() + static_cast<std::size_t>(y) * fb.stride +
                      static_cast<std::size_t>(x) * 4;
    p[0] = static_cast<std::uint8_t>(std::lround(rgb[2])); // B
    p[1] = static_cast<std::uint8_t>(std::lround(rgb[1])); // G
    p[2] = static_cast<std::uint8_t>(std::lround(rgb[0])); // R
    p[3] = 0;
}

// Bilinear sample at continuous coordinates (pixel centres at +0.5),
// clamped to the image; `wrapX` wraps columns (a 360-degree panorama).
void sample(const image::Image8& img, double x, double y, bool wrapX, float out[3])
{
    const double fx = x - 0.5, fy = std::clamp(y - 0.5, 0.0, img.height - 1.0);
    const int x0 = static_cast<int>(std::floor(fx));
    const int y0 = static_cast<int>(std::floor(fy));
    const double ax = fx - x0, ay = fy - y0;
    auto col = [&](int c) {
        if (wrapX)
            return ((c % img.width) + img.width) % img.width;
        return std::clamp(c, 0, img.width - 1);
    };
    const int y1 = std::min(y0 + 1, img.height - 1);
    const int ch = img.channels;
    for (int c = 0; c < 3; ++c) {
        const int cc = ch == 1 ? 0 : c;
        auto at = [&](int px, int py) {
            return static_cast<double>(
                img.samples[(static_cast<std::size_t>(py) * img.width + col(px)) * ch + cc]);
        };
        const double top = at(x0, y0) * (1 - ax) + at(x0 + 1, y0) * ax;
        const double bottom = at(x0, y1) * (1 - ax) + at(x0 + 1, y1) * ax;
        out[c] = static_cast<float>(top * (1 - ay) + bottom * ay);
    }
}

Rect clip(const Rect& r, const Framebuffer& fb)
{
    const int x0 = std::max(r.x, 0), y0 = std::max(r.y, 0);
    const int x1 = std::min(r.x + r.width, fb.width), y1 = std::min(r.y + r.height, fb.height);
    return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

} // namespace

void drawScaled(const image::Image8& src, const Rect& s, Framebuffer& fb, const Rect& d)
{
    if (d.width <= 0 || d.height <= 0 || s.width <= 0 || s.height <= 0 || src.width <= 0)
        return;
    const Rect visible = clip(d, fb);
    const double sx = static_cast<double>(s.width) / d.width;
    const double sy = static_cast<double>(s.height) / d.height;
    float rgb[3];
    for (int y = visible.y; y < visible.y + visible.height; ++y)
        for (int x = visible.x; x < visible.x + visible.width; ++x) {
            sample(src, s.x + (x - d.x + 0.5) * sx, s.y + (y - d.y + 0.5) * sy, false, rgb);
            putPixel(fb, x, y, rgb);
        }
}

Status drawRectilinear(const image::Image8& panorama, const lut::PanoramaGrid& grid,
                       const RoiView& view, Framebuffer& fb, const Rect& d)
{
    if (d.width <= 0 || d.height <= 0)
        return ok();
    lut::GridParams params;
    params.type = lut::GridType::rectilinear;
    params.width = d.width;
    params.height = d.height;
    params.yaw = view.yaw;
    params.pitch = view.pitch;
    params.hfov = view.hfov;
    auto viewGrid = lut::PanoramaGrid::create(params);
    if (!viewGrid)
        return fail(viewGrid.error().context("ROI view: "));
    const double scaleX = static_cast<double>(panorama.width) / grid.width();
    const double scaleY = static_cast<double>(panorama.height) / grid.height();
    const bool wrap = grid.params().lonMax - grid.params().lonMin > 6.28;
    const Rect visible = clip(d, fb);
    float rgb[3];
    const float black[3] = {0, 0, 0};
    for (int y = visible.y; y < visible.y + visible.height; ++y)
        for (int x = visible.x; x < visible.x + visible.width; ++x) {
            auto pixel = grid.pixelOf(viewGrid->direction(x - d.x, y - d.y));
            if (!pixel) {
                putPixel(fb, x, y, black);
                continue;
            }
            sample(panorama, pixel->x() * scaleX, pixel->y() * scaleY, wrap, rgb);
            putPixel(fb, x, y, rgb);
        }
    return ok();
}

Status compose(const image::Image8& panorama, const lut::PanoramaGrid& grid, FitMode mode,
               std::span<const RoiView> views, Framebuffer& fb)
{
    clear(fb);
    if (views.empty()) {
        const auto plan = planFit(panorama.width, panorama.height, fb.width, fb.height, mode);
        drawScaled(panorama, plan.source, fb, plan.destination);
        return ok();
    }
    const auto layout = planMultiView(panorama.width, panorama.height, fb.width, fb.height,
                                      views.size());
    drawScaled(panorama, {0, 0, panorama.width, panorama.height}, fb, layout.panorama);
    for (std::size_t i = 0; i < views.size(); ++i)
        if (auto s = drawRectilinear(panorama, grid, views[i], fb, layout.views[i]); !s)
            return s;
    return ok();
}

void composeStitchedViews(const image::Image8& panorama, std::span<const image::Image8* const> views, Framebuffer& fb)
{
    clear(fb);
    const auto layout = planMultiView(panorama.width, panorama.height, fb.width, fb.height, views.size());
    drawScaled(panorama, {0, 0, panorama.width, panorama.height}, fb, layout.panorama);
    for (std::size_t i = 0; i < views.size(); ++i) {
        const image::Image8& view = *views[i];
        const Rect& tile = layout.views[i];
        auto plan = planFit(view.width, view.height, tile.width, tile.height, FitMode::letterbox);
        plan.destination.x += tile.x;
        plan.destination.y += tile.y;
        drawScaled(view, plan.source, fb, plan.destination);
    }
}

} // namespace camhead::output
