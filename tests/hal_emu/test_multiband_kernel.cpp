// The multi-band blending datapath (hal/kernels multiband.hpp, multiband.md): exact
// reconstruction, agreement where the cameras agree, and a seam spread over the levels.
#include "camhead/kernels/multiband.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <random>

using namespace camhead::kernels::multiband;

namespace {

Plane randomImage(int w, int h, std::uint32_t seed)
{
    std::mt19937 random(seed);
    std::uniform_int_distribution<std::int32_t> value(0, 1 << 18); // u16.16 with gain up to 4
    Plane p(w, h, 3);
    for (auto& v : p.samples)
        v = value(random);
    return p;
}

Plane filled(int w, int h, int channels, std::int32_t value)
{
    Plane p(w, h, channels);
    std::fill(p.samples.begin(), p.samples.end(), value);
    return p;
}

} // namespace

TEST_CASE("multiband: one camera holding every pixel comes back exactly, at any size and depth", "[multiband]")
{
    for (const auto& [w, h] : {std::pair{37, 23}, std::pair{64, 32}, std::pair{1, 5}, std::pair{2, 2}})
        for (int levels = kMinLevels; levels <= kMaxLevels; ++levels) {
            const Plane image = randomImage(w, h, std::uint32_t(w * 100 + levels));
            Blender blender(w, h, levels);
            blender.add(image, filled(w, h, 1, kMaskOne));
            INFO(w << "x" << h << ", " << levels << " levels");
            CHECK(blender.result().samples == image.samples);
        }
}

TEST_CASE("multiband: cameras that agree blend to their common image whatever the masks", "[multiband]")
{
    const int w = 53, h = 31;
    const Plane image = randomImage(w, h, 7);
    std::mt19937 random(9);
    Plane a(w, h, 1), b(w, h, 1);
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
        const bool first = random() % 2 == 0;
        a.samples[i] = first ? kMaskOne : 0;
        b.samples[i] = first ? 0 : kMaskOne;
    }
    Blender blender(w, h, 4);
    blender.add(image, a);
    blender.add(image, b);
    CHECK(blender.result().samples == image.samples);
}

TEST_CASE("multiband: a brightness step between two cameras is spread over the coarse levels", "[multiband]")
{
    // Camera A reads 20000 everywhere, B 30000 (a gain mismatch); A holds the left half.
    const int w = 128, h = 16;
    Plane left(w, h, 1), right(w, h, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            (x < w / 2 ? left : right).at(x, y, 0) = kMaskOne;
    auto blend = [&](int levels) {
        Blender blender(w, h, levels);
        blender.add(filled(w, h, 3, 20000), left);
        blender.add(filled(w, h, 3, 30000), right);
        return blender.result();
    };
    const Plane one = blend(1), four = blend(4);
    int widest1 = 0, widest4 = 0; // the largest step between neighbours in row 8
    for (int x = 1; x < w; ++x) {
        widest1 = std::max(widest1, std::abs(one.at(x, 8, 0) - one.at(x - 1, 8, 0)));
        widest4 = std::max(widest4, std::abs(four.at(x, 8, 0) - four.at(x - 1, 8, 0)));
        CHECK(four.at(x, 8, 0) >= four.at(x - 1, 8, 0) - 1); // monotone (to rounding)
    }
    INFO("largest neighbour step: 1 level " << widest1 << ", 4 levels " << widest4 << " (the step is 10000)");
    CHECK(widest1 < 10000);
    CHECK(widest4 * 4 < widest1);
    // Far from the seam each camera's own value (the transition is about 2^levels pixels wide).
    CHECK(four.at(2, 8, 0) == 20000);
    CHECK(four.at(w - 3, 8, 0) == 30000);
}

TEST_CASE("multiband: sizes and depths outside the datapath are refused", "[multiband]")
{
    CHECK_THROWS_AS(Blender(0, 4, 4), std::invalid_argument);
    CHECK_THROWS_AS(Blender(8, 8, 0), std::invalid_argument);
    CHECK_THROWS_AS(Blender(8, 8, kMaxLevels + 1), std::invalid_argument);
    Blender blender(8, 8, 2);
    CHECK_THROWS_AS(blender.add(Plane(8, 4, 3), Plane(8, 8, 1)), std::invalid_argument);
}
