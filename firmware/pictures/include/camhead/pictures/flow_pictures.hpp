// Flow pictures with their keys: the colour-wheel picture with a colour-wheel disc and
// the magnitude picture with a 0..max "px/frame" scale bar.
#pragma once

#include "camhead/flow/flow_filter.hpp"
#include "camhead/image/image.hpp"

namespace camhead::pictures {

// The largest finite |w| of the field in pixels per frame (0 for an empty field).
float largestFlowMagnitude(const flow::FlowField& flow);

// flow::colourWheel(flow, maxMagnitude) with a key strip below: a disc coloured by the
// same mapping (direction = hue as seen in image coordinates, x right and y down;
// length = saturation, the disc's edge at the maximum) and the text
// "max N px/frame". maxMagnitude <= 0: the field's largest, as colourWheel does.
image::Image8 annotatedColourWheel(const flow::FlowField& flow, float maxMagnitude = 0.0f);

// flow::magnitudeImage(flow, maxMagnitude) (grey, as RGB) with a black-to-white scale
// bar below from 0 to the maximum, labelled "|flow|" and "px/frame".
image::Image8 annotatedMagnitude(const flow::FlowField& flow, float maxMagnitude = 0.0f);

} // namespace camhead::pictures
