// Display mode selection: a configured mode, or the best EDID mode the transmitter can drive.
#pragma once

#include "camhead/output/edid.hpp"

#include <optional>
#include <string>

namespace camhead::output {

struct ModeRequest {
    // "1080p60", "1920x1080@60", "vic16"; empty: choose from the EDID.
    std::string configured;
    // The transmitter's TMDS/pixel clock limit (ADV7511: 165 MHz).
    std::uint32_t maxPixelClockKhz = 165000;
};

struct ModeChoice {
    VideoTiming timing;
    bool fallback = false; // no usable EDID or no EDID mode fits
    std::string reason;    // one line for the log: why this mode
};

// Configured mode: used when it fits the clock limit (refused otherwise,
// naming both); a mode the EDID does not announce is used with a note.
// Otherwise the EDID's preferred timing when it fits and is progressive,
// else the largest progressive mode under the limit (refresh nearest 60 Hz
// breaks ties, CTA before DMT), else the 640x480 fallback. A null EDID
// (unreadable or unplugged) gives the fallback.
Result<ModeChoice> selectMode(const Edid* edid, const ModeRequest& request);

} // namespace camhead::output
