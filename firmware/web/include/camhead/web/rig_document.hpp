// /api/rig: what the page draws the rig, the viewer and the camera thumbnails from.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/lut/lut.hpp"

#include <nlohmann/json.hpp>

namespace camhead::web {

// {"panorama": {width, height, projection ("equirectangular", "cylindrical",
//  "constant-pixel-density", "rectilinear"), haov, vaov, vOffset (degrees)},
//  "cameras": [{slot, id, yaw_deg, pitch_deg, fov_deg, region}]} with one camera per rig
// camera (slot = its index) and region {x0, x1, y0, y1} the panorama columns and rows where
// it is the strongest contribution (x1 < x0: the columns wrap around the seam), or null
// where it contributes nothing (down, or outside the LUT).
nlohmann::json rigDocument(const calib::Rig& rig, const lut::Lut& lut);

} // namespace camhead::web
