// A camera through libcamera (Debian's 0.0.x API): one stream (raw Bayer or
// YUV), buffers from libcamera's allocator (dmabufs of the V4L2 driver), the
// firmware's exposure applied with AeEnable = false, ExposureTime and
// AnalogueGain per request, and each frame reporting the values its request
// metadata says it was exposed with.
#pragma once

#include "camhead/capture/source.hpp"

#include <memory>

namespace camhead::capture {

// Null when this build has no libcamera (the factory then refuses the backend).
std::unique_ptr<Source> makeLibcameraSource(const std::string& cameraId);
bool libcameraAvailable();

} // namespace camhead::capture
