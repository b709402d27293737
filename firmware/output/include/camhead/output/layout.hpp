// Fitting the panorama to a display: letterbox or crop, and a multi-view layout with rectilinear ROI views.
#pragma once

#include "camhead/image/image.hpp"
#include "camhead/lut/panorama_grid.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace camhead::output {

struct Rect {
    int x = 0, y = 0, width = 0, height = 0;
    bool operator==(const Rect&) const = default;
};

enum class FitMode : std::uint8_t {
    letterbox, // whole panorama, scaled to fit, black bands
    crop,      // fills the display, the panorama's sides (or top/bottom) cut
};

// Which part of the source goes where on the display (aspect kept).
struct FitPlan {
    Rect source;
    Rect destination;
};
FitPlan planFit(int sourceWidth, int sourceHeight, int displayWidth, int displayHeight, FitMode mode);

// A region of interest shown as a pinhole view of the panorama.
struct RoiView {
    double yaw = 0, pitch = 0, hfov = 1.5707963267948966; // radians
};

// GigaEye II-style multi-display: the panorama letterboxed across the top
// part of the display and the ROI views in a row of equal tiles below it
// (the panorama gets the top half when views exist).
struct MultiViewLayout {
    Rect panorama;
    std::vector<Rect> views;
};
MultiViewLayout planMultiView(int panoramaWidth, int panoramaHeight, int displayWidth,
                              int displayHeight, std::size_t viewCount);

// An RGB888 frame written into a framebuffer of the scan-out's XRGB8888
// layout (little-endian 0xXXRRGGBB), bilinear scaling.
struct Framebuffer {
    std::span<std::uint8_t> bytes;
    int width = 0;
    int height = 0;
    std::uint32_t stride = 0;
};
void clear(Framebuffer& fb);
void drawScaled(const image::Image8& source, const Rect& sourceRect, Framebuffer& fb,
                const Rect& destination);
// The view through `view` of an equirectangular panorama on `grid`, into
// `destination`; directions off the panorama stay black.
Status drawRectilinear(const image::Image8& panorama, const lut::PanoramaGrid& grid,
                       const RoiView& view, Framebuffer& fb, const Rect& destination);

// The multi-view layout with views stitched by the stitcher at source resolution (camheadd
// --view, hdmi:views=...): each picture letterboxed into its tile, not resampled from the
// panorama.
void composeStitchedViews(const image::Image8& panorama, std::span<const image::Image8* const> views, Framebuffer& fb);

// The whole display: letterbox/crop, or the multi-view layout when views are given.
Status compose(const image::Image8& panorama, const lut::PanoramaGrid& grid, FitMode mode,
               std::span<const RoiView> views, Framebuffer& fb);

} // namespace camhead::output
