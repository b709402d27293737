// One capture of camheadd --output raw:DIR read back: DIR/frame-NNNNNN/frame.json and each
// camera's 16-bit RGB PNG, the codes shifted back down to what the receiver delivered. Every
// camhead-calib command that reads a capture reads it through this.
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/calib/rig_calibration.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace camhead::calibcli {

struct RawCameraFrame {
    unsigned slot = 0;             // rig camera index
    std::string file;              // cam<slot>.png
    int width = 0;
    int height = 0;
    std::vector<std::uint16_t> rgb; // interleaved R, G, B receiver codes, width * height * 3
    double exposureUs = 0;         // 0 when frame.json does not say
    double gain = 0;               // 0 when frame.json does not say
};

struct RawFrames {
    std::string dir;
    std::uint64_t frame = 0; // the daemon's frame index
    unsigned bits = 0;       // code depth
    unsigned black = 0;      // black level, codes
    unsigned white = 0;      // the largest code, 2^bits - 1
    std::vector<RawCameraFrame> cameras; // in frame.json's order, each slot once
};

// Reads the capture in `dir` for a rig of `rigCameras` cameras. Errors: Errc::invalid_argument
// for a manifest that is not camhead-raw-frames version 1 or does not fit the rig (a usage
// error: wrong directory or rig), not_found for a missing frame.json, other codes for unreadable or malformed images.
Result<RawFrames> loadRawFrames(const std::string& dir, std::size_t rigCameras);

// The capture as the grey frames the feature and corner detectors read: (R + 2G + B) / 4 above
// black, over the code range, square-rooted (a display-like encoding: the detectors' thresholds
// are for such), one per rig camera (empty for a camera the capture does not hold).
calib::RigCapture greyCapture(const RawFrames& frames, std::size_t cameras);

// Exit status for a loadRawFrames error: 2 for invalid_argument and not_found (no such
// capture), 1 otherwise.
int rawFramesExitStatus(const Error& error);

} // namespace camhead::calibcli
