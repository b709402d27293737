// CTA-861 and VESA DMT timing tables and the small arithmetic on a timing.
#include "camhead/output/timing.hpp"

#include <array>
#include <charconv>
#include <cstdio>

namespace camhead::output {

double VideoTiming::refreshHz() const
{
    if (hTotal() <= 0 || vTotal() <= 0)
        return 0.0;
    double lines = vTotal();
    if (interlaced && oddFieldExtraLine)
        lines += 0.5;
    return pixelClockKhz * 1000.0 / (static_cast<double>(hTotal()) * lines);
}

std::string VideoTiming::describe() const
{
    char text[96];
    std::snprintf(text, sizeof text, "%dx%d%s@%.2f (%dx%d, %.3f MHz)", width(), height(),
                  interlaced ? "i" : "", refreshHz(), hTotal(),
                  interlaced ? 2 * vTotal() + (oddFieldExtraLine ? 1 : 0) : vTotal(),
                  pixelClockKhz / 1000.0);
    return text;
}

Status VideoTiming::validate() const
{
    struct Field {
        const char* name;
        int value;
    };
    const Field fields[] = {{"horizontal active", hActive}, {"horizontal front porch", hFrontPorch},
                            {"horizontal sync", hSync},     {"horizontal back porch", hBackPorch},
                            {"vertical active", vActive},   {"vertical front porch", vFrontPorch},
                            {"vertical sync", vSync},       {"vertical back porch", vBackPorch}};
    for (const auto& field : fields)
        if (field.value <= 0)
            return fail(Errc::invalid_argument, std::string("timing ") + describe() + ": " +
                                                    field.name + " is " +
                                                    std::to_string(field.value) +
                                                    ", must be positive");
    if (pixelClockKhz == 0)
        return fail(Errc::invalid_argument, "timing " + describe() + ": pixel clock is zero");
    if (hTotal() > 16384 || vTotal() > 16384)
        return fail(Errc::invalid_argument,
                    "timing " + describe() + ": totals above 16384 pixels or lines");
    return ok();
}

namespace {

constexpr VideoTiming mode(int ha, int hfp, int hs, int hbp, int va, int vfp, int vs, int vbp,
                           std::uint32_t khz, bool hp, bool vp, bool interlaced = false)
{
    VideoTiming t;
    t.hActive = ha;
    t.hFrontPorch = hfp;
    t.hSync = hs;
    t.hBackPorch = hbp;
    t.vActive = va;
    t.vFrontPorch = vfp;
    t.vSync = vs;
    t.vBackPorch = vbp;
    t.pixelClockKhz = khz;
    t.hsyncPositive = hp;
    t.vsyncPositive = vp;
    t.interlaced = interlaced;
    return t;
}

constexpr bool P = true;
constexpr bool N = false;
constexpr bool I = true;

struct VicEntry {
    int vic;
    VideoTiming timing;
};

// CTA-861-G table 1 (VICs 1..64 and 93..107; 65..92 are 64:27 duplicates
// of sizes this firmware never drives and are left out).
constexpr VideoTiming v480i = mode(1440, 38, 124, 114, 240, 4, 3, 15, 27000, N, N, I);
constexpr VideoTiming v576i = mode(1440, 24, 126, 138, 288, 2, 3, 19, 27000, N, N, I);
constexpr VideoTiming v480p = mode(720, 16, 62, 60, 480, 9, 6, 30, 27000, N, N);
constexpr VideoTiming v576p = mode(720, 12, 64, 68, 576, 5, 5, 39, 27000, N, N);
constexpr VideoTiming v720p60 = mode(1280, 110, 40, 220, 720, 5, 5, 20, 74250, P, P);
constexpr VideoTiming v720p50 = mode(1280, 440, 40, 220, 720, 5, 5, 20, 74250, P, P);
constexpr VideoTiming v1080i60 = mode(1920, 88, 44, 148, 540, 2, 5, 15, 74250, P, P, I);
constexpr VideoTiming v1080i50 = mode(1920, 528, 44, 148, 540, 2, 5, 15, 74250, P, P, I);
constexpr VideoTiming v1080p60 = mode(1920, 88, 44, 148, 1080, 4, 5, 36, 148500, P, P);
constexpr VideoTiming v1080p50 = mode(1920, 528, 44, 148, 1080, 4, 5, 36, 148500, P, P);

constexpr VideoTiming clock(VideoTiming t, std::uint32_t khz)
{
    t.pixelClockKhz = khz;
    return t;
}
constexpr VideoTiming progressiveHalf(VideoTiming t) // 240p/288p: one field repeated
{
    t.interlaced = false;
    return t;
}
constexpr VideoTiming widen(VideoTiming t, int factor, std::uint32_t khz)
{
    t.hActive *= factor;
    t.hFrontPorch *= factor;
    t.hSync *= factor;
    t.hBackPorch *= factor;
    t.pixelClockKhz = khz;
    return t;
}
constexpr VideoTiming evenFields(VideoTiming t)
{
    t.oddFieldExtraLine = false;
    return t;
}

constexpr VideoTiming uhd(int width, int hfp, int hbp, std::uint32_t khz)
{
    return mode(width, hfp, 88, hbp, 2160, 8, 10, 72, khz, P, P);
}

const std::array vicTable = {
    VicEntry{1, mode(640, 16, 96, 48, 480, 10, 2, 33, 25175, N, N)},
    VicEntry{2, v480p},
    VicEntry{3, v480p},
    VicEntry{4, v720p60},
    VicEntry{5, v1080i60},
    VicEntry{6, v480i},
    VicEntry{7, v480i},
    VicEntry{8, progressiveHalf(v480i)},
    VicEntry{9, progressiveHalf(v480i)},
    VicEntry{10, widen(v480i, 2, 54000)},
    VicEntry{11, widen(v480i, 2, 54000)},
    VicEntry{12, widen(progressiveHalf(v480i), 2, 54000)},
    VicEntry{13, widen(progressiveHalf(v480i), 2, 54000)},
    VicEntry{14, mode(1440, 32, 124, 120, 480, 9, 6, 30, 54000, N, N)},
    VicEntry{15, mode(1440, 32, 124, 120, 480, 9, 6, 30, 54000, N, N)},
    VicEntry{16, v1080p60},
    VicEntry{17, v576p},
    VicEntry{18, v576p},
    VicEntry{19, v720p50},
    VicEntry{20, v1080i50},
    VicEntry{21, v576i},
    VicEntry{22, v576i},
    VicEntry{23, progressiveHalf(v576i)},
    VicEntry{24, progressiveHalf(v576i)},
    VicEntry{25, widen(v576i, 2, 54000)},
    VicEntry{26, widen(v576i, 2, 54000)},
    VicEntry{27, widen(progressiveHalf(v576i), 2, 54000)},
    VicEntry{28, widen(progressiveHalf(v576i), 2, 54000)},
    VicEntry{29, mode(1440, 24, 128, 136, 576, 5, 5, 39, 54000, N, N)},
    VicEntry{30, mode(1440, 24, 128, 136, 576, 5, 5, 39, 54000, N, N)},
    VicEntry{31, v1080p50},
    VicEntry{32, mode(1920, 638, 44, 148, 1080, 4, 5, 36, 74250, P, P)},
    VicEntry{33, clock(v1080p50, 74250)},
    VicEntry{34, clock(v1080p60, 74250)},
    VicEntry{35, mode(2880, 64, 248, 240, 480, 9, 6, 30, 108000, N, N)},
    VicEntry{36, mode(2880, 64, 248, 240, 480, 9, 6, 30, 108000, N, N)},
    VicEntry{37, mode(2880, 48, 256, 272, 576, 5, 5, 39, 108000, N, N)},
    VicEntry{38, mode(2880, 48, 256, 272, 576, 5, 5, 39, 108000, N, N)},
    VicEntry{39, evenFields(mode(1920, 32, 168, 184, 540, 23, 5, 57, 72000, P, N, I))},
    VicEntry{40, clock(v1080i50, 148500)},
    VicEntry{41, clock(v720p50, 148500)},
    VicEntry{42, clock(v576p, 54000)},
    VicEntry{43, clock(v576p, 54000)},
    VicEntry{44, clock(v576i, 54000)},
    VicEntry{45, clock(v576i, 54000)},
    VicEntry{46, clock(v1080i60, 148500)},
    VicEntry{47, clock(v720p60, 148500)},
    VicEntry{48, clock(v480p, 54000)},
    VicEntry{49, clock(v480p, 54000)},
    VicEntry{50, clock(v480i, 54000)},
    VicEntry{51, clock(v480i, 54000)},
    VicEntry{52, clock(v576p, 108000)},
    VicEntry{53, clock(v576p, 108000)},
    VicEntry{54, clock(v576i, 108000)},
    VicEntry{55, clock(v576i, 108000)},
    VicEntry{56, clock(v480p, 108000)},
    VicEntry{57, clock(v480p, 108000)},
    VicEntry{58, clock(v480i, 108000)},
    VicEntry{59, clock(v480i, 108000)},
    VicEntry{60, mode(1280, 1760, 40, 220, 720, 5, 5, 20, 59400, P, P)},
    VicEntry{61, mode(1280, 2420, 40, 220, 720, 5, 5, 20, 74250, P, P)},
    VicEntry{62, mode(1280, 1760, 40, 220, 720, 5, 5, 20, 74250, P, P)},
    VicEntry{63, clock(v1080p60, 297000)},
    VicEntry{64, clock(v1080p50, 297000)},
    VicEntry{93, uhd(3840, 1276, 296, 297000)},
    VicEntry{94, uhd(3840, 1056, 296, 297000)},
    VicEntry{95, uhd(3840, 176, 296, 297000)},
    VicEntry{96, uhd(3840, 1056, 296, 594000)},
    VicEntry{97, uhd(3840, 176, 296, 594000)},
    VicEntry{98, uhd(4096, 1020, 296, 297000)},
    VicEntry{99, uhd(4096, 968, 128, 297000)},
    VicEntry{100, uhd(4096, 88, 128, 297000)},
    VicEntry{101, uhd(4096, 968, 128, 594000)},
    VicEntry{102, uhd(4096, 88, 128, 594000)},
    VicEntry{103, uhd(3840, 1276, 296, 297000)},
    VicEntry{104, uhd(3840, 1056, 296, 297000)},
    VicEntry{105, uhd(3840, 176, 296, 297000)},
    VicEntry{106, uhd(3840, 1056, 296, 594000)},
    VicEntry{107, uhd(3840, 176, 296, 594000)},
};

// VESA DMT 1.0 rev 13 entries the established and common standard timings
// name; the non-DMT IBM/Apple established modes carry id 0.
const std::array dmtEntries = {
    DmtEntry{0, mode(720, 18, 108, 54, 400, 12, 2, 35, 28320, N, P), 70, false},
    DmtEntry{0, mode(720, 18, 108, 54, 400, 12, 2, 35, 35500, N, P), 88, false},
    DmtEntry{0x04, mode(640, 16, 96, 48, 480, 10, 2, 33, 25175, N, N), 60, false},
    DmtEntry{0, mode(640, 64, 64, 96, 480, 3, 3, 39, 30240, N, N), 67, false},
    DmtEntry{0x05, mode(640, 24, 40, 128, 480, 9, 3, 28, 31500, N, N), 72, false},
    DmtEntry{0x06, mode(640, 16, 64, 120, 480, 1, 3, 16, 31500, N, N), 75, false},
    DmtEntry{0x08, mode(800, 24, 72, 128, 600, 1, 2, 22, 36000, P, P), 56, false},
    DmtEntry{0x09, mode(800, 40, 128, 88, 600, 1, 4, 23, 40000, P, P), 60, false},
    DmtEntry{0x0a, mode(800, 56, 120, 64, 600, 37, 6, 23, 50000, P, P), 72, false},
    DmtEntry{0x0b, mode(800, 16, 80, 160, 600, 1, 3, 21, 49500, P, P), 75, false},
    DmtEntry{0, mode(832, 32, 64, 224, 624, 1, 3, 39, 57284, N, N), 75, false},
    DmtEntry{0x0f, mode(1024, 8, 176, 56, 384, 1, 4, 20, 44900, P, P, I), 87, false},
    DmtEntry{0x10, mode(1024, 24, 136, 160, 768, 3, 6, 29, 65000, N, N), 60, false},
    DmtEntry{0x11, mode(1024, 24, 136, 144, 768, 3, 6, 29, 75000, N, N), 70, false},
    DmtEntry{0x12, mode(1024, 16, 96, 176, 768, 1, 3, 28, 78750, P, P), 75, false},
    DmtEntry{0x24, mode(1280, 16, 144, 248, 1024, 1, 3, 38, 135000, P, P), 75, false},
    DmtEntry{0, mode(1152, 32, 128, 144, 870, 3, 3, 39, 100000, N, N), 75, false},
    DmtEntry{0x15, mode(1152, 64, 128, 256, 864, 1, 3, 32, 108000, P, P), 75, false},
    DmtEntry{0x55, mode(1280, 110, 40, 220, 720, 5, 5, 20, 74250, P, P), 60, false},
    DmtEntry{0x17, mode(1280, 64, 128, 192, 768, 3, 7, 20, 79500, N, P), 60, false},
    DmtEntry{0x1c, mode(1280, 72, 128, 200, 800, 3, 6, 22, 83500, N, P), 60, false},
    DmtEntry{0x20, mode(1280, 96, 112, 312, 960, 1, 3, 36, 108000, P, P), 60, false},
    DmtEntry{0x23, mode(1280, 48, 112, 248, 1024, 1, 3, 38, 108000, P, P), 60, false},
    DmtEntry{0x51, mode(1366, 70, 143, 213, 768, 3, 3, 24, 85500, P, P), 60, false},
    DmtEntry{0x2a, mode(1400, 88, 144, 232, 1050, 3, 4, 32, 121750, N, P), 60, false},
    DmtEntry{0x2f, mode(1440, 80, 152, 232, 900, 3, 6, 25, 106500, N, P), 60, false},
    DmtEntry{0x53, mode(1600, 24, 80, 96, 900, 1, 3, 96, 108000, P, P), 60, true},
    DmtEntry{0x33, mode(1600, 64, 192, 304, 1200, 1, 3, 46, 162000, P, P), 60, false},
    DmtEntry{0x3a, mode(1680, 104, 176, 280, 1050, 3, 6, 30, 146250, N, P), 60, false},
    DmtEntry{0x52, v1080p60, 60, false},
    DmtEntry{0x44, mode(1920, 48, 32, 80, 1200, 3, 6, 26, 154000, P, N), 60, true},
};

} // namespace

Result<VideoTiming> ctaVic(int vic)
{
    for (const auto& entry : vicTable)
        if (entry.vic == vic)
            return entry.timing;
    return fail(Errc::not_found, "CTA-861 VIC " + std::to_string(vic) + " is not in the table");
}

Result<VideoTiming> hdmiVic(int vic)
{
    static constexpr int cta[] = {95, 94, 93, 98};
    if (vic < 1 || vic > 4)
        return fail(Errc::not_found, "HDMI VIC " + std::to_string(vic) + " is not defined (1..4)");
    return ctaVic(cta[vic - 1]);
}

std::span<const DmtEntry> dmtTable() { return dmtEntries; }

const DmtEntry* findDmt(int width, int height, int refresh)
{
    const DmtEntry* found = nullptr;
    for (const auto& entry : dmtEntries) {
        if (entry.timing.width() != width || entry.timing.height() != height ||
            entry.nominalRefresh != refresh || entry.timing.interlaced)
            continue;
        if (!found || (found->reducedBlanking && !entry.reducedBlanking))
            found = &entry;
    }
    return found;
}

namespace {
bool parseInt(std::string_view text, int& value)
{
    if (text.empty())
        return false;
    auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc() && end == text.data() + text.size();
}
} // namespace

Result<VideoTiming> timingByName(std::string_view name)
{
    const std::string quoted = "mode '" + std::string(name) + "'";
    int width = 0;
    int height = 0;
    int refresh = 0;
    bool interlaced = false;
    if (name.starts_with("vic")) {
        int vic = 0;
        if (!parseInt(name.substr(3), vic))
            return fail(Errc::parse, quoted + ": expected vic<number>");
        return ctaVic(vic);
    }
    if (auto x = name.find('x'); x != std::string_view::npos) {
        auto at = name.find('@');
        if (at == std::string_view::npos || !parseInt(name.substr(0, x), width) ||
            !parseInt(name.substr(x + 1, at - x - 1), height) ||
            !parseInt(name.substr(at + 1), refresh))
            return fail(Errc::parse, quoted + ": expected WIDTHxHEIGHT@HZ, e.g. 1920x1080@60");
    } else {
        auto p = name.find_first_of("pi");
        if (p == std::string_view::npos || !parseInt(name.substr(0, p), height) ||
            !parseInt(name.substr(p + 1), refresh))
            return fail(Errc::parse, quoted + ": expected e.g. 1080p60, 720p50 or 1920x1080@60");
        interlaced = name[p] == 'i';
        width = height * 16 / 9;
        if (height == 480 || height == 576)
            width = interlaced ? 1440 : 720;
        if (height == 2160)
            width = 3840;
    }
    for (const auto& entry : vicTable) {
        const auto& t = entry.timing;
        if (t.width() == width && t.height() == height && t.interlaced == interlaced &&
            static_cast<int>(t.refreshHz() + 0.5) == refresh)
            return t;
    }
    if (!interlaced)
        if (const auto* dmt = findDmt(width, height, refresh))
            return dmt->timing;
    return fail(Errc::not_found, quoted + " is neither a CTA-861 nor a VESA DMT mode this "
                                          "firmware knows; give a VIC or a listed mode");
}

VideoTiming fallbackTiming() { return vicTable[0].timing; }

} // namespace camhead::output
