#include "camhead/kernels/multiband.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>

namespace camhead::kernels::multiband {

namespace {

// Whole-sample symmetric extension: -1 -> 1, n -> n - 2 (a single sample repeats).
int mirror(int i, int n)
{
    if (n == 1)
        return 0;
    while (i < 0 || i >= n)
        i = i < 0 ? -i : 2 * (n - 1) - i;
    return i;
}

// floor(a / b) for b > 0.
std::int64_t floorDiv(std::int64_t a, std::int64_t b)
{
    const std::int64_t q = a / b;
    return q * b > a ? q - 1 : q;
}

// Mirrored source index of every tap position -2 .. n + 1.
std::vector<int> mirrorTable(int n)
{
    std::vector<int> table(std::size_t(n) + 4);
    for (int i = -2; i < n + 2; ++i)
        table[std::size_t(i + 2)] = mirror(i, n);
    return table;
}

// Resizes `plane` (keeping its storage when the size is the same).
void shape(Plane& plane, int w, int h, int ch)
{
    plane.width = w;
    plane.height = h;
    plane.channels = ch;
    plane.samples.resize(std::size_t(w) * std::size_t(h) * std::size_t(ch));
}

constexpr std::array<std::int64_t, 5> kTaps53{-1, 2, 6, 2, -1};
constexpr std::array<std::int64_t, 5> kTapsBinomial{1, 4, 6, 4, 1};

// A separable 5-tap lowpass and decimation by 2 in x and y into `out`: taps t,
// (sum + bias) >> shift. `rows` is scratch.
void reduceInto(const Plane& in, Plane& out, std::vector<std::int64_t>& rows, const std::array<std::int64_t, 5>& t,
                int shift)
{
    const int w = (in.width + 1) / 2, h = (in.height + 1) / 2, ch = in.channels;
    const std::size_t rowLength = std::size_t(w) * std::size_t(ch);
    const std::vector<int> mx = mirrorTable(in.width), my = mirrorTable(in.height);
    // Horizontal pass at the kept columns, every row (int64: no rounding between the passes).
    rows.resize(rowLength * std::size_t(in.height));
    for (int y = 0; y < in.height; ++y) {
        const std::int32_t* src = in.samples.data() + std::size_t(y) * std::size_t(in.width) * std::size_t(ch);
        std::int64_t* to = rows.data() + std::size_t(y) * rowLength;
        for (int x = 0; x < w; ++x) {
            const int* taps = mx.data() + 2 * x; // positions 2x-2 .. 2x+2
            for (int c = 0; c < ch; ++c) {
                std::int64_t s = 0;
                for (int k = 0; k < 5; ++k)
                    s += t[std::size_t(k)] * src[std::size_t(taps[k]) * std::size_t(ch) + std::size_t(c)];
                to[std::size_t(x) * std::size_t(ch) + std::size_t(c)] = s;
            }
        }
    }
    shape(out, w, h, ch);
    const std::int64_t bias = std::int64_t(1) << (shift - 1);
    for (int y = 0; y < h; ++y) {
        const int* taps = my.data() + 2 * y;
        const std::int64_t* r[5];
        for (int k = 0; k < 5; ++k)
            r[k] = rows.data() + std::size_t(taps[k]) * rowLength;
        std::int32_t* to = out.samples.data() + std::size_t(y) * rowLength;
        for (std::size_t i = 0; i < rowLength; ++i)
            to[i] = std::int32_t((t[0] * r[0][i] + t[1] * r[1][i] + t[2] * r[2][i] + t[3] * r[3][i] + t[4] * r[4][i] +
                                  bias) >> shift);
    }
}

// expand() into `out`; `rows` is scratch.
void expandInto(const Plane& in, Plane& out, int width, int height, std::vector<std::int64_t>& rows)
{
    const int ch = in.channels;
    const std::size_t fineRow = std::size_t(width) * std::size_t(ch);
    // Horizontal: every coarse row at the fine width, twice the interpolated value.
    rows.resize(fineRow * std::size_t(in.height));
    for (int y = 0; y < in.height; ++y) {
        const std::int32_t* src = in.samples.data() + std::size_t(y) * std::size_t(in.width) * std::size_t(ch);
        std::int64_t* to = rows.data() + std::size_t(y) * fineRow;
        for (int x = 0; x < width; ++x) {
            const int j = std::min(x / 2, in.width - 1), j1 = std::min(x / 2 + 1, in.width - 1);
            for (int c = 0; c < ch; ++c) {
                const std::int64_t a = src[std::size_t(j) * std::size_t(ch) + std::size_t(c)];
                to[std::size_t(x) * std::size_t(ch) + std::size_t(c)] =
                    x % 2 == 0 ? 2 * a : a + src[std::size_t(j1) * std::size_t(ch) + std::size_t(c)];
            }
        }
    }
    // Vertical, then (sum + 2) >> 2.
    shape(out, width, height, ch);
    for (int y = 0; y < height; ++y) {
        const int j = std::min(y / 2, in.height - 1), j1 = std::min(y / 2 + 1, in.height - 1);
        const std::int64_t* a = rows.data() + std::size_t(j) * fineRow;
        const std::int64_t* b = rows.data() + std::size_t(y % 2 == 0 ? j : j1) * fineRow;
        std::int32_t* to = out.samples.data() + std::size_t(y) * fineRow;
        for (std::size_t i = 0; i < fineRow; ++i)
            to[i] = std::int32_t((a[i] + b[i] + 2) >> 2);
    }
}

} // namespace

Plane reduce53(const Plane& in)
{
    Plane out;
    std::vector<std::int64_t> rows;
    reduceInto(in, out, rows, kTaps53, 6);
    return out;
}

Plane reduceBinomial(const Plane& in)
{
    Plane out;
    std::vector<std::int64_t> rows;
    reduceInto(in, out, rows, kTapsBinomial, 8);
    return out;
}

Plane expand(const Plane& in, int width, int height)
{
    Plane out;
    std::vector<std::int64_t> rows;
    expandInto(in, out, width, height, rows);
    return out;
}

Blender::Blender(int width, int height, int levels) : width_(width), height_(height), levels_(levels)
{
    if (width < 1 || height < 1 || levels < kMinLevels || levels > kMaxLevels)
        throw std::invalid_argument("multiband: " + std::to_string(width) + "x" + std::to_string(height) + ", " +
                                    std::to_string(levels) + " levels");
    int w = width, h = height;
    for (int l = 0; l <= levels; ++l) {
        sizes_.emplace_back(w, h);
        num_.emplace_back(std::size_t(w) * std::size_t(h) * 3, 0);
        den_.emplace_back(std::size_t(w) * std::size_t(h), 0);
        gauss_.emplace_back();
        masks_.emplace_back();
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
}

void Blender::add(const Plane& rgb, const Plane& mask)
{
    if (rgb.width != width_ || rgb.height != height_ || rgb.channels != 3 || mask.width != width_ ||
        mask.height != height_ || mask.channels != 1)
        throw std::invalid_argument("multiband: a camera plane of another size");
    // Level l's Gaussian and mask are the caller's planes at 0, then the scratch levels.
    const Plane* g = &rgb;
    const Plane* m = &mask;
    for (int l = 0; l <= levels_; ++l) {
        const std::size_t li = std::size_t(l);
        const bool top = l == levels_;
        if (!top) {
            reduceInto(*g, gauss_[li + 1], rows_, kTaps53, 6);
            expandInto(gauss_[li + 1], up_, g->width, g->height, rows_);
        }
        auto& num = num_[li];
        auto& den = den_[li];
        for (std::size_t p = 0; p < den.size(); ++p) {
            const std::int64_t wgt = m->samples[p];
            if (wgt == 0)
                continue;
            den[p] += wgt;
            for (std::size_t c = 0; c < 3; ++c) // the Laplacian; the top level keeps its Gaussian
                num[3 * p + c] += wgt * (std::int64_t(g->samples[3 * p + c]) - (top ? 0 : up_.samples[3 * p + c]));
        }
        if (!top) {
            reduceInto(*m, masks_[li + 1], rows_, kTapsBinomial, 8);
            g = &gauss_[li + 1];
            m = &masks_[li + 1];
        }
    }
}

void Blender::reset()
{
    for (auto& num : num_)
        std::fill(num.begin(), num.end(), 0);
    for (auto& den : den_)
        std::fill(den.begin(), den.end(), 0);
}

const Plane& Blender::result()
{
    // Level l's blend into b: the mask-weighted mean, rounded half up; 0 where no mask reaches.
    auto blendInto = [&](int l, Plane& b) {
        const auto [w, h] = sizes_[std::size_t(l)];
        shape(b, w, h, 3);
        const auto& num = num_[std::size_t(l)];
        const auto& den = den_[std::size_t(l)];
        for (std::size_t p = 0; p < den.size(); ++p)
            for (std::size_t c = 0; c < 3; ++c)
                b.samples[3 * p + c] =
                    den[p] > 0 ? std::int32_t(floorDiv(2 * num[3 * p + c] + den[p], 2 * den[p])) : 0;
    };
    // Collapsed from the top down in the Gaussian scratch planes (free once every camera is
    // in); level 0 ends in gauss_[0], which add() never uses.
    blendInto(levels_, gauss_[std::size_t(levels_)]);
    for (int l = levels_ - 1; l >= 0; --l) {
        Plane& b = gauss_[std::size_t(l)];
        blendInto(l, b);
        expandInto(gauss_[std::size_t(l + 1)], up_, b.width, b.height, rows_);
        for (std::size_t i = 0; i < b.samples.size(); ++i)
            b.samples[i] += up_.samples[i];
    }
    for (auto& v : gauss_[0].samples)
        v = std::max(v, 0);
    return gauss_[0];
}

} // namespace camhead::kernels::multiband
