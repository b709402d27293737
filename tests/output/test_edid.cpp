// EDID parser on real monitor EDIDs, checked against Debian's edid-decode, and on corrupted blobs.
#include "camhead/output/edid.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>

using namespace camhead;
using namespace camhead::output;

namespace {

const std::filesystem::path edidDir = std::filesystem::path(CAMHEAD_DATA_DIR) / "edid";
// Every EDID blob of the shared data (three real monitors today).
std::vector<std::string> edidFileNames()
{
    std::vector<std::string> names;
    std::error_code ec; // a missing data folder leaves the list empty; the tests then fail
    for (const auto& entry : std::filesystem::directory_iterator(edidDir, ec))
        if (entry.path().extension() == ".bin")
            names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}
const std::vector<std::string> edidFiles = edidFileNames();

std::vector<std::uint8_t> readBytes(const std::filesystem::path& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// One mode line as edid-decode prints it.
struct DecodedMode {
    int width = 0;
    int height = 0;
    bool interlaced = false;
    double refreshHz = 0;
    double pixelClockMhz = 0;
    bool formula = false; // GTF/CVT: computed, not tabled
};

std::string describe(const DecodedMode& m)
{
    char text[96];
    std::snprintf(text, sizeof text, "%dx%d%s@%.3f %.3f MHz", m.width, m.height,
                  m.interlaced ? "i" : "", m.refreshHz, m.pixelClockMhz);
    return text;
}

DecodedMode fromTiming(const NamedTiming& named)
{
    const auto& t = named.timing;
    return {t.width(), t.height(), t.interlaced, t.refreshHz(), t.pixelClockKhz / 1000.0,
            named.source == TimingSource::formula};
}

bool haveEdidDecode() { return std::system("edid-decode --help >/dev/null 2>&1") != 127 * 256; }

// The mode list of edid-decode's base and CTA-861 blocks (other extension
// blocks, e.g. DisplayID, are not ours to parse), skipping the VIC lists
// that only repeat SVDs (the YCbCr 4:2:0 capability map).
std::vector<DecodedMode> edidDecodeModes(const std::filesystem::path& file, std::string& preferred)
{
    const std::string command = "edid-decode '" + file.string() + "' 2>/dev/null";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
    REQUIRE(pipe);
    std::string output;
    std::array<char, 4096> buffer;
    while (auto n = std::fread(buffer.data(), 1, buffer.size(), pipe.get()))
        output.append(buffer.data(), n);
    static const std::regex modeLine(
        R"(^\s+(DMT 0x[0-9a-f]+|IBM|Apple|VIC\s+\d+|HDMI VIC \d+|DTD\s+\d+|GTF|CVT)\s*:\s+(\d+)x(\d+)(i?)\s+([\d.]+) Hz.*\s([\d.]+) MHz)");
    std::vector<DecodedMode> modes;
    bool ourBlock = false;
    bool repeatList = false;
    std::size_t start = 0;
    while (start < output.size()) {
        auto end = output.find('\n', start);
        if (end == std::string::npos)
            end = output.size();
        const std::string line = output.substr(start, end - start);
        start = end + 1;
        if (line.starts_with("Block ")) {
            ourBlock = line.find("Base EDID") != std::string::npos ||
                       line.find("CTA-861") != std::string::npos;
            continue;
        }
        if (line.size() > 2 && line[0] == ' ' && line[1] == ' ' && line[2] != ' ')
            repeatList = line.find("4:2:0") != std::string::npos;
        std::smatch m;
        if (!ourBlock || repeatList || !std::regex_search(line, m, modeLine))
            continue;
        DecodedMode mode{std::stoi(m[2]), std::stoi(m[3]), m[4] == "i", std::stod(m[5]),
                         std::stod(m[6]), m[1] == "GTF" || m[1] == "CVT"};
        if (preferred.empty() && m[1].str().starts_with("DTD"))
            preferred = describe(mode);
        modes.push_back(mode);
    }
    return modes;
}

} // namespace

TEST_CASE("the Dell 2408WFP base block decodes field by field", "[edid]")
{
    auto edid = readEdidFile(edidDir / "dell-2408wfp-dp.bin");
    REQUIRE(edid);
    CHECK(edid->manufacturer == "DEL");
    CHECK(edid->productCode == 41003);
    CHECK(edid->serialNumber == 842091859u);
    CHECK(edid->weekOfManufacture == 47);
    CHECK(edid->yearOfManufacture == 2008);
    CHECK(edid->version == 1);
    CHECK(edid->revision == 4);
    CHECK(edid->monitorName == "DELL 2408WFP");
    CHECK(edid->serialString == "G283H8BI21MS");
    REQUIRE(edid->rangeLimits);
    CHECK(edid->rangeLimits->minVerticalHz == 56);
    CHECK(edid->rangeLimits->maxVerticalHz == 76);
    CHECK(edid->rangeLimits->maxHorizontalKhz == 83);
    CHECK(edid->rangeLimits->maxPixelClockMhz == 170);
    CHECK(edid->cta.empty());
    CHECK_FALSE(edid->isHdmi());
    auto preferred = edid->preferred();
    REQUIRE(preferred);
    CHECK(preferred->width() == 1920);
    CHECK(preferred->height() == 1200);
    CHECK(preferred->pixelClockKhz == 154000);
    CHECK(preferred->hFrontPorch == 48);
    CHECK(preferred->hSync == 32);
    CHECK(preferred->hBackPorch == 80);
    CHECK(preferred->vFrontPorch == 3);
    CHECK(preferred->vSync == 6);
    CHECK(preferred->vBackPorch == 26);
    CHECK(preferred->hsyncPositive);
    CHECK_FALSE(preferred->vsyncPositive);
}

TEST_CASE("the Dell P2415Q CTA block carries SVDs, the HDMI vendor block and YCbCr", "[edid]")
{
    auto edid = readEdidFile(edidDir / "dell-p2415q-hdmi2.0.bin");
    REQUIRE(edid);
    REQUIRE(edid->cta.size() == 1);
    const auto& cta = edid->cta[0];
    CHECK(cta.revision == 3);
    CHECK(cta.ycbcr444);
    CHECK(cta.ycbcr422);
    CHECK(edid->supportsYcbcr444());
    REQUIRE(cta.svds.size() == 24);
    CHECK(cta.svds.front() == 16);
    CHECK(cta.svds.back() == 96);
    REQUIRE(cta.hdmi);
    CHECK(cta.hdmi->physicalAddress == 0x2000);
    CHECK(cta.hdmi->maxTmdsClockMhz == 600);
    CHECK(cta.hdmi->hdmiVics == std::vector<int>{3, 2, 1});
    REQUIRE(cta.detailed.size() == 3);
    CHECK(cta.detailed[0].interlaced);
    CHECK(cta.detailed[0].height() == 1080);
    CHECK(cta.detailed[0].refreshHz() == Approx(60.0));
    CHECK(edid->preferred()->width() == 3840);
    CHECK(edid->preferred()->pixelClockKhz == 594000);
}

TEST_CASE("the CTA table holds 1080p60 as 2200x1125 at 148.5 MHz", "[edid][timing]")
{
    auto t = ctaVic(16);
    REQUIRE(t);
    CHECK(t->hTotal() == 2200);
    CHECK(t->vTotal() == 1125);
    CHECK(t->pixelClockKhz == 148500);
    CHECK(t->refreshHz() == Approx(60.0));
    CHECK(timingByName("1080p60").value() == *t);
    CHECK(timingByName("1920x1080@60").value() == *t);
    CHECK(timingByName("vic16").value() == *t);
    CHECK(timingByName("1024x768@60").value().pixelClockKhz == 65000);
    CHECK(timingByName("1080x1920@60").error().code() == Errc::not_found);
    CHECK(timingByName("fast").error().code() == Errc::parse);
    CHECK(fallbackTiming().width() == 640);
    CHECK(fallbackTiming().refreshHz() == Approx(59.94).epsilon(1e-4));
    CHECK(ctaVic(200).error().message().find("VIC 200") != std::string::npos);
}

TEST_CASE("every shared EDID gives edid-decode's preferred timing and mode list", "[edid]")
{
    if (!haveEdidDecode()) {
        // Expectations derived once from edid-decode 0.1~git20220315 on these files.
        WARN("edid-decode is not installed; comparing with recorded preferred timings");
        const std::pair<const char*, int> expected[] = {
            {"dell-2408wfp-dp.bin", 1920}, {"dell-p2415q-hdmi2.0.bin", 3840},
            {"acer-xv273k-dp.bin", 3840}};
        for (auto [file, width] : expected)
            CHECK(readEdidFile(edidDir / file).value().preferred()->width() == width);
        return;
    }
    REQUIRE(edidFiles.size() >= 3);
    for (const auto& file : edidFiles) {
        INFO(file);
        std::string preferred;
        const auto reference = edidDecodeModes(edidDir / file, preferred);
        CHECK(reference.size() >= 12); // the smallest (Dell 2408WFP) lists 12 modes
        auto edid = readEdidFile(edidDir / file);
        REQUIRE(edid);
        REQUIRE(edid->preferred());
        CHECK(describe(fromTiming({TimingSource::detailed, 1, *edid->preferred(), false})) ==
              preferred);
        const auto modes = edid->modes();
        REQUIRE(modes.size() == reference.size());
        for (std::size_t i = 0; i < modes.size(); ++i) {
            const auto ours = fromTiming(modes[i]);
            const auto& theirs = reference[i];
            INFO("mode " << i << ": ours " << describe(ours) << ", edid-decode "
                         << describe(theirs));
            CHECK(ours.width == theirs.width);
            CHECK(ours.height == theirs.height);
            CHECK(ours.interlaced == theirs.interlaced);
            CHECK(ours.refreshHz == Approx(theirs.refreshHz).margin(0.001));
            // Formula timings: edid-decode rounds the GTF/CVT clock differently.
            CHECK(ours.pixelClockMhz ==
                  Approx(theirs.pixelClockMhz).epsilon(theirs.formula ? 5e-3 : 1e-6));
        }
    }
}

TEST_CASE("short, truncated and headerless blobs are refused by name", "[edid]")
{
    const auto bytes = readBytes(edidDir / "dell-p2415q-hdmi2.0.bin");
    auto tooShort = parseEdid(std::span(bytes).first(100));
    REQUIRE_FALSE(tooShort);
    CHECK(tooShort.error().message().find("100 bytes") != std::string::npos);
    auto truncated = parseEdid(std::span(bytes).first(128));
    REQUIRE_FALSE(truncated);
    CHECK(truncated.error().message().find("1 extension blocks") != std::string::npos);
    auto noHeader = bytes;
    noHeader[0] = 0x12;
    CHECK(parseEdid(noHeader).error().message().find("header") != std::string::npos);
    CHECK(readEdidFile(edidDir / "absent.bin").error().code() == Errc::not_found);
}

TEST_CASE("every byte flipped in turn is caught, by checksum or by content", "[edid]")
{
    REQUIRE(edidFiles.size() >= 3);
    for (const auto& file : edidFiles) {
        const auto original = readBytes(edidDir / file);
        for (std::size_t i = 0; i < original.size(); ++i) {
            auto bytes = original;
            bytes[i] ^= 0xff;
            auto flipped = parseEdid(bytes);
            INFO(file << " byte " << i);
            REQUIRE_FALSE(flipped);
            CHECK(flipped.error().code() == Errc::parse);
            CHECK(flipped.error().message().find("EDID") != std::string::npos);
            // With the checksum repaired the content checks alone must hold:
            // no crash, and either a clear error or a parse that still has a
            // preferred timing that validates or a clear reason it does not.
            const std::size_t block = i / 128;
            unsigned sum = 0;
            for (std::size_t b = block * 128; b < block * 128 + 127; ++b)
                sum += bytes[b];
            bytes[block * 128 + 127] = static_cast<std::uint8_t>(0x100 - (sum & 0xff));
            auto repaired = parseEdid(bytes);
            if (!repaired) {
                CHECK(repaired.error().code() == Errc::parse);
                CHECK_FALSE(repaired.error().message().empty());
            } else {
                for (const auto& mode : repaired->modes())
                    CHECK(mode.timing.hTotal() > mode.timing.hActive);
            }
        }
    }
}

namespace {

std::filesystem::path writeScratch(const char* name, const std::vector<std::uint8_t>& bytes)
{
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return path;
}

} // namespace

TEST_CASE("an EDID file holds exactly its announced blocks: trailing data is refused", "[edid]")
{
    auto bytes = readBytes(edidDir / "dell-p2415q-hdmi2.0.bin");
    REQUIRE(bytes.size() == 256);
    CHECK(readEdidFile(writeScratch("camhead-edid-exact.bin", bytes)));
    bytes.push_back(0);
    const auto oneMore = writeScratch("camhead-edid-trailing.bin", bytes);
    auto trailing = readEdidFile(oneMore);
    REQUIRE_FALSE(trailing);
    CHECK(trailing.error().code() == Errc::parse);
    CHECK(trailing.error().message() ==
          oneMore.string() + ": 257 bytes, but the EDID announces 1 extension blocks (256 bytes): "
                             "trailing data after the last block");
    bytes.resize(1 << 20, 0); // a 1 MB file that starts with a valid EDID
    const auto big = writeScratch("camhead-edid-big.bin", bytes);
    auto refused = readEdidFile(big);
    REQUIRE_FALSE(refused);
    CHECK(refused.error().message() == big.string() + ": 1048576 bytes, larger than the limit of 32768 bytes");
    auto zero = readEdidFile("/dev/zero");
    REQUIRE_FALSE(zero);
    CHECK(zero.error().message() == "/dev/zero: larger than the limit of 32768 bytes");
    for (const auto& path : {oneMore, big, std::filesystem::temp_directory_path() / "camhead-edid-exact.bin"})
        std::filesystem::remove(path);
}

TEST_CASE("an EDID file error names the file once", "[edid]")
{
    auto bytes = readBytes(edidDir / "dell-p2415q-hdmi2.0.bin");
    bytes[127] ^= 0x01; // base block checksum
    const auto path = writeScratch("camhead-edid-bad.bin", bytes);
    auto edid = readEdidFile(path);
    REQUIRE_FALSE(edid);
    CHECK(edid.error().message().find(path.string() + ": EDID block 0 byte 127 (0x7f): checksum mismatch") == 0);
    std::filesystem::remove(path);
}
