// Mode selection per shared EDID under the ADV7511's 165 MHz limit, configured modes and fallbacks.
#include "camhead/output/mode_select.hpp"

#include <catch2/catch.hpp>

using namespace camhead;
using namespace camhead::output;

namespace {
const std::filesystem::path edidDir = std::filesystem::path(CAMHEAD_DATA_DIR) / "edid";
Edid load(const char* name) { return readEdidFile(edidDir / name).value(); }
} // namespace

TEST_CASE("the 2408WFP's preferred 1920x1200 at 154 MHz fits the ADV7511", "[mode]")
{
    const auto edid = load("dell-2408wfp-dp.bin");
    auto choice = selectMode(&edid, {});
    REQUIRE(choice);
    CHECK_FALSE(choice->fallback);
    CHECK(choice->timing == *edid.preferred());
    CHECK(choice->reason == "the monitor's preferred timing");
}

TEST_CASE("4K monitors get 1080p60 when the preferred mode is above 165 MHz", "[mode]")
{
    for (const char* name : {"dell-p2415q-hdmi2.0.bin", "acer-xv273k-dp.bin"}) {
        INFO(name);
        const auto edid = load(name);
        auto choice = selectMode(&edid, {});
        REQUIRE(choice);
        CHECK(choice->timing == ctaVic(16).value());
        CHECK(choice->reason.find("does not fit") != std::string::npos);
    }
}

TEST_CASE("a faster transmitter gets the 4K monitor's preferred mode", "[mode]")
{
    const auto edid = load("dell-p2415q-hdmi2.0.bin");
    auto choice = selectMode(&edid, {"", 600000});
    REQUIRE(choice);
    CHECK(choice->timing.width() == 3840);
    CHECK(choice->timing.refreshHz() == Approx(60.0));
}

TEST_CASE("a configured mode is used, noted when not announced, refused above the limit", "[mode]")
{
    const auto edid = load("dell-2408wfp-dp.bin");
    auto p720 = selectMode(&edid, {"720p60", 165000});
    REQUIRE(p720);
    CHECK(p720->timing.hTotal() == 1650);
    CHECK(p720->reason.find("not announced") != std::string::npos);
    auto xga = selectMode(&edid, {"1024x768@60", 165000});
    REQUIRE(xga);
    CHECK(xga->reason == "configured mode 1024x768@60");
    auto uhd = selectMode(&edid, {"2160p60", 165000});
    REQUIRE_FALSE(uhd);
    CHECK(uhd.error().code() == Errc::refused);
    CHECK(uhd.error().message().find("594.0 MHz") != std::string::npos);
    CHECK(selectMode(&edid, {"huge", 165000}).error().code() == Errc::parse);
}

TEST_CASE("no EDID or nothing under the limit gives the 640x480 fallback", "[mode]")
{
    auto none = selectMode(nullptr, {});
    REQUIRE(none);
    CHECK(none->fallback);
    CHECK(none->timing == fallbackTiming());
    const auto edid = load("dell-2408wfp-dp.bin");
    auto tiny = selectMode(&edid, {"", 20000});
    REQUIRE(tiny);
    CHECK(tiny->fallback);
    CHECK(tiny->reason.find("20.0 MHz") != std::string::npos);
}
