// gigaeye_golden (issue #22, docs/tile-link.md): is an assembled panorama byte-identical to the
// single-board golden stitch? Reads the unpartitioned LUT, the camera frames every cluster wrote
// for one frame (camheadd --output raw:DIR; the DIRs in board order, so the cameras come in the
// source LUT's order) and the concentrator's PNG of that frame; prints the differing bytes.
// A measurement run by hand (bsp/emu-gigaeye/run.sh with GOLDEN=1), not a ctest.
//
//   gigaeye_golden --lut FILE.lut --panorama FILE.png FRAMEDIR...
//
// Exit 0 identical, 1 different, 2 usage or unreadable input.
#include "golden_frames.hpp"

#include "camhead/lut/lut_file.hpp"

#include <cstdio>
#include <cstring>

using namespace camhead;

int main(int argc, char** argv)
{
    std::string lutFile, panorama;
    std::vector<std::string> dirs;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--lut") == 0 && i + 1 < argc)
            lutFile = argv[++i];
        else if (std::strcmp(argv[i], "--panorama") == 0 && i + 1 < argc)
            panorama = argv[++i];
        else if (argv[i][0] == '-') {
            std::fprintf(stderr, "gigaeye_golden: unknown option %s\n", argv[i]);
            return 2;
        } else
            dirs.emplace_back(argv[i]);
    }
    if (lutFile.empty() || panorama.empty() || dirs.empty()) {
        std::fprintf(stderr, "usage: gigaeye_golden --lut FILE.lut --panorama FILE.png FRAMEDIR...\n");
        return 2;
    }
    auto lut = lut::readLutFile(lutFile);
    if (!lut) {
        std::fprintf(stderr, "gigaeye_golden: %s\n", lut.error().describe().c_str());
        return 2;
    }
    test::RawFrames raw;
    for (const auto& d : dirs)
        if (auto s = test::appendRawFrames(d, raw); !s) {
            std::fprintf(stderr, "gigaeye_golden: %s\n", s.error().describe().c_str());
            return 2;
        }
    auto image = image::readPng8(panorama);
    if (!image) {
        std::fprintf(stderr, "gigaeye_golden: %s\n", image.error().describe().c_str());
        return 2;
    }
    auto golden = test::goldenSingleBoard(*lut, raw);
    if (!golden) {
        std::fprintf(stderr, "gigaeye_golden: %s\n", golden.error().describe().c_str());
        return 2;
    }
    if (image->samples.size() != golden->size()) {
        std::fprintf(stderr, "gigaeye_golden: the panorama has %zu bytes, the golden stitch %zu\n",
                     image->samples.size(), golden->size());
        return 1;
    }
    std::size_t differ = 0, pixels = 0;
    for (std::size_t i = 0; i < golden->size(); i += 3) {
        bool d = false;
        for (std::size_t k = 0; k < 3; ++k)
            if (image->samples[i + k] != (*golden)[i + k]) {
                ++differ;
                d = true;
            }
        pixels += d ? 1 : 0;
    }
    double lo = raw.exposureUs.empty() ? 0 : raw.exposureUs[0], hi = lo;
    for (const double us : raw.exposureUs) {
        lo = std::min(lo, us);
        hi = std::max(hi, us);
    }
    std::printf("%s: %dx%d, %zu cameras (exposure %.1f..%.1f us): %zu of %zu bytes differ (%zu pixels) from the "
                "single-board golden stitch of %s%s\n",
                panorama.c_str(), image->width, image->height, raw.rgb48.size(), lo, hi, differ, golden->size(),
                pixels, lutFile.c_str(), differ == 0 ? ": byte-identical" : "");
    return differ == 0 ? 0 : 1;
}
