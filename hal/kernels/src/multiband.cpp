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

// A separable 5-tap lowpass and decimation by 2 in x and y: taps t, (sum + bias) >> shift.
Plane reduce(const Plane& in, const std::array<std::int64_t, 5>& t, int shift)
{
    const int w = (in.width + 1) / 2, h = (in.height + 1) / 2, ch = in.channels;
    // Horizontal pass at the kept columns, every row (int64: no rounding between the passes).
    std::vector<std::int64_t> rows(std::size_t(w) * std::size_t(in.height) * std::size_t(ch));
    for (int y = 0; y < in.height; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < ch; ++c) {
                std::int64_t s = 0;
                for (int k = -2; k <= 2; ++k)
                    s += t[std::size_t(k + 2)] * in.at(mirror(2 * x + k, in.width), y, c);
                rows[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * std::size_t(ch) + std::size_t(c)] = s;
            }
    Plane out(w, h, ch);
    const std::int64_t bias = std::int64_t(1) << (shift - 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < ch; ++c) {
                std::int64_t s = 0;
                for (int k = -2; k <= 2; ++k)
                    s += t[std::size_t(k + 2)] *
                         rows[(std::size_t(mirror(2 * y + k, in.height)) * std::size_t(w) + std::size_t(x)) *
                                  std::size_t(ch) +
                              std::size_t(c)];
                out.at(x, y, c) = std::int32_t((s + bias) >> shift);
            }
    return out;
}

} // namespace

Plane reduce53(const Plane& in) { return reduce(in, {-1, 2, 6, 2, -1}, 6); }

Plane reduceBinomial(const Plane& in) { return reduce(in, {1, 4, 6, 4, 1}, 8); }

Plane expand(const Plane& in, int width, int height)
{
    const int ch = in.channels;
    // Twice the interpolated value at (x, y) of the coarse plane along one axis.
    auto sample2 = [](int i, int n, auto get) -> std::int64_t {
        const int j = i / 2;
        if (i % 2 == 0)
            return 2 * std::int64_t(get(std::min(j, n - 1)));
        return std::int64_t(get(std::min(j, n - 1))) + get(std::min(j + 1, n - 1));
    };
    Plane out(width, height, ch);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < ch; ++c) {
                const std::int64_t s = sample2(y, in.height, [&](int yy) {
                    return sample2(x, in.width, [&](int xx) { return in.at(xx, yy, c); });
                });
                out.at(x, y, c) = std::int32_t((s + 2) >> 2);
            }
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
        w = (w + 1) / 2;
        h = (h + 1) / 2;
    }
}

void Blender::add(const Plane& rgb, const Plane& mask)
{
    if (rgb.width != width_ || rgb.height != height_ || rgb.channels != 3 || mask.width != width_ ||
        mask.height != height_ || mask.channels != 1)
        throw std::invalid_argument("multiband: a camera plane of another size");
    Plane g = rgb, m = mask;
    for (int l = 0; l <= levels_; ++l) {
        // The Laplacian of this level (the top level keeps its Gaussian) and the next Gaussian.
        Plane next, laplacian = g;
        if (l < levels_) {
            next = reduce53(g);
            const Plane up = expand(next, g.width, g.height);
            for (std::size_t i = 0; i < laplacian.samples.size(); ++i)
                laplacian.samples[i] -= up.samples[i];
        }
        auto& num = num_[std::size_t(l)];
        auto& den = den_[std::size_t(l)];
        for (std::size_t p = 0; p < den.size(); ++p) {
            const std::int64_t wgt = m.samples[p];
            if (wgt == 0)
                continue;
            den[p] += wgt;
            for (std::size_t c = 0; c < 3; ++c)
                num[3 * p + c] += wgt * laplacian.samples[3 * p + c];
        }
        if (l < levels_) {
            g = std::move(next);
            m = reduceBinomial(m);
        }
    }
}

Plane Blender::result() const
{
    // Each level's blend: the mask-weighted mean, rounded half up; 0 where no mask reaches.
    auto blended = [&](int l) {
        const auto [w, h] = sizes_[std::size_t(l)];
        Plane b(w, h, 3);
        const auto& num = num_[std::size_t(l)];
        const auto& den = den_[std::size_t(l)];
        for (std::size_t p = 0; p < den.size(); ++p)
            if (den[p] > 0)
                for (std::size_t c = 0; c < 3; ++c)
                    b.samples[3 * p + c] = std::int32_t(floorDiv(2 * num[3 * p + c] + den[p], 2 * den[p]));
        return b;
    };
    Plane r = blended(levels_);
    for (int l = levels_ - 1; l >= 0; --l) {
        Plane b = blended(l);
        const Plane up = expand(r, b.width, b.height);
        for (std::size_t i = 0; i < b.samples.size(); ++i)
            b.samples[i] += up.samples[i];
        r = std::move(b);
    }
    for (auto& v : r.samples)
        v = std::max(v, 0);
    return r;
}

} // namespace camhead::kernels::multiband
