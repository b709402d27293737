// Mode selection over the EDID's announced modes under the transmitter's pixel-clock limit.
#include "camhead/output/mode_select.hpp"

#include <cmath>

namespace camhead::output {

namespace {

std::string mhz(std::uint32_t khz) { return std::to_string(khz / 1000) + "." +
                                            std::to_string(khz % 1000 / 100) + " MHz"; }

bool fits(const VideoTiming& t, const Edid& edid, std::uint32_t limitKhz)
{
    if (t.interlaced || t.pixelClockKhz > limitKhz || !t.validate())
        return false;
    if (edid.rangeLimits && edid.rangeLimits->maxPixelClockMhz > 0 &&
        t.pixelClockKhz > static_cast<std::uint32_t>(edid.rangeLimits->maxPixelClockMhz) * 1000)
        return false;
    return true;
}

bool announced(const Edid& edid, const VideoTiming& t)
{
    for (const auto& mode : edid.modes())
        if (mode.timing.width() == t.width() && mode.timing.height() == t.height() &&
            mode.timing.interlaced == t.interlaced &&
            std::abs(mode.timing.refreshHz() - t.refreshHz()) < 0.5)
            return true;
    return false;
}

} // namespace

Result<ModeChoice> selectMode(const Edid* edid, const ModeRequest& request)
{
    if (!request.configured.empty()) {
        auto timing = timingByName(request.configured);
        if (!timing)
            return fail(timing.error().context("configured output mode: "));
        if (timing->pixelClockKhz > request.maxPixelClockKhz)
            return fail(Errc::refused, "configured output mode " + timing->describe() +
                                           " needs a " + mhz(timing->pixelClockKhz) +
                                           " pixel clock, the transmitter drives at most " +
                                           mhz(request.maxPixelClockKhz));
        ModeChoice choice{*timing, false, "configured mode " + request.configured};
        if (edid && !announced(*edid, *timing))
            choice.reason += " (not announced by the monitor's EDID; it may not show it)";
        return choice;
    }
    if (!edid)
        return ModeChoice{fallbackTiming(), true, "no EDID: safe fallback 640x480@60 (VIC 1)"};
    if (auto preferred = edid->preferred(); preferred && fits(*preferred, *edid,
                                                              request.maxPixelClockKhz))
        return ModeChoice{*preferred, false, "the monitor's preferred timing"};
    const NamedTiming* best = nullptr;
    auto score = [](const NamedTiming& m) {
        return std::pair{m.timing.width() * m.timing.height(),
                         -std::abs(m.timing.refreshHz() - 60.0)};
    };
    const auto modes = edid->modes();
    for (const auto& mode : modes) {
        if (!fits(mode.timing, *edid, request.maxPixelClockKhz))
            continue;
        if (!best || score(mode) > score(*best) ||
            (score(mode) == score(*best) && mode.source == TimingSource::cta_vic &&
             best->source != TimingSource::cta_vic))
            best = &mode;
    }
    if (!best)
        return ModeChoice{fallbackTiming(), true,
                          "no EDID mode fits the " + mhz(request.maxPixelClockKhz) +
                              " transmitter limit: safe fallback 640x480@60 (VIC 1)"};
    std::string reason = "largest announced mode under the " + mhz(request.maxPixelClockKhz) +
                         " transmitter limit";
    if (auto preferred = edid->preferred())
        reason += " (preferred " + preferred->describe() + " does not fit)";
    return ModeChoice{best->timing, false, reason};
}

} // namespace camhead::output
