// Flow pictures and statistics: Middlebury colour wheel, magnitude map, mean magnitude per region.
#pragma once

#include "camhead/flow/flow_filter.hpp"
#include "camhead/image/image.hpp"

#include <vector>

namespace camhead::flow {

// The standard Middlebury colour coding (Baker et al., the 55-colour wheel of
// colorcode.cpp): hue is the flow direction, saturation its length relative
// to `maxMagnitude` (<= 0: the largest magnitude in the field). Flow beyond
// the maximum is drawn darker, as in the reference code. 3-channel RGB.
image::Image8 colourWheel(const FlowField& flow, float maxMagnitude = 0.0f);

// |w| mapped linearly from 0..maxMagnitude (<= 0: the field's largest) to 0..255, grey.
image::Image8 magnitudeImage(const FlowField& flow, float maxMagnitude = 0.0f);

// Mean |w| in pixels per frame over a grid of cols x rows equal regions, row
// by row (region (c, r) at index r * cols + c). cols and rows are clamped to
// 1..the field's width/height.
std::vector<float> meanMagnitudePerRegion(const FlowField& flow, int cols, int rows);

// Mean flow u, v and |w| in pixels per frame over the window [x0, x1) x
// [y0, y1), clamped to the field (all zero when the window is empty).
struct MeanFlow {
    float u = 0, v = 0, magnitude = 0;
};
MeanFlow meanFlow(const FlowField& flow, int x0, int y0, int x1, int y1);

} // namespace camhead::flow
