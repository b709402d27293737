// Flow-filter golden model: image pyramid, propagation, update, smoothing; float and fixed point.
#include "camhead/flow/flow_filter.hpp"

#include <algorithm>
#include <array>
#include <barrier>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

namespace camhead::flow {

namespace {

// ---------------------------------------------------------------------------
// Arithmetic of the two variants. Every stage of the pipeline below is written
// once; these policies say how a sum of integer filter taps is normalised,
// how flow is stored and how the update divides.
template <typename T> struct Arith;

template <> struct Arith<float> {
    using Acc = float;
    static constexpr float one = 1.0f; // intensity 1.0 in the image model
    static float fromU8(std::uint8_t c) { return float(c) * (1.0f / 255.0f); }
    // [1 4 6 4 1] first pass (its result is one more smoothing pass away from A0)
    static float smoothFirst(float s) { return s * (1.0f / 16.0f); }
    static float smoothSecond(float s) { return s * (1.0f / 16.0f); }
    static float derivative(float s) { return s * (1.0f / 8.0f); }
    static float down(float s) { return s * 0.25f; }
    static float box(float s) { return s * 0.2f; }
    static float upFinish(float s) { return s * (1.0f / 8.0f); } // /16 taps, x2 flow
    static float pixels(float px) { return px; }
    static float toPixels(float q) { return q; }
    static float gamma(float g) { return g; }
    using Flux = float;
    // q - dt * (velocity times upwind difference)
    struct Step {
        float dt;
        explicit Step(int n) : dt(1.0f / float(n)) {}
        float operator()(float q, float flux) const { return q - dt * flux; }
    };
    // correction along g of the residual r: g * r / (gamma + |g|^2)
    static void update(float gx, float gy, float r, float gamma, float max, float& u, float& v)
    {
        const float k = r / (gamma + gx * gx + gy * gy);
        const float nu = u + gx * k, nv = v + gy * k;
        // NaN or Inf -> 0, written as selects so the row loop vectorises
        const bool finite = std::abs(nu) + std::abs(nv) <= 3.0e38f;
        u = finite ? clampFlow(nu, max) : 0.0f;
        v = finite ? clampFlow(nv, max) : 0.0f;
    }
    static float clampFlow(float q, float max) { return std::min(std::max(q, -max), max); }
    static float bilinear(const Plane<float>& p, int x, int y, float dx, float dy)
    {
        // floor by truncation after an offset: flows never reach 256 pixels
        const float sx = float(x) - dx, sy = float(y) - dy;
        const int ix = int(sx + 256.0f) - 256, iy = int(sy + 256.0f) - 256;
        const float fx = sx - float(ix), fy = sy - float(iy);
        if (ix >= 0 && iy >= 0 && ix < p.width - 1 && iy < p.height - 1) {
            const float* q = p.row(iy) + ix;
            const float* q1 = q + p.width;
            return (q[0] * (1 - fx) + q[1] * fx) * (1 - fy) + (q1[0] * (1 - fx) + q1[1] * fx) * fy;
        }
        const int x0 = std::clamp(ix, 0, p.width - 1), x1 = std::clamp(ix + 1, 0, p.width - 1);
        const int y0 = std::clamp(iy, 0, p.height - 1), y1 = std::clamp(iy + 1, 0, p.height - 1);
        const float* r0 = p.row(y0);
        const float* r1 = p.row(y1);
        return (r0[x0] * (1 - fx) + r0[x1] * fx) * (1 - fy) + (r1[x0] * (1 - fx) + r1[x1] * fx) * fy;
    }
};

template <> struct Arith<std::int32_t> {
    using Acc = std::int32_t;
    static constexpr int flowBits = 10;
    static constexpr std::int32_t one = 1 << 16;
    static std::int32_t fromU8(std::uint8_t c) { return std::int32_t((std::uint32_t(c) * 4096u * 2u + 255u) / 510u); }
    static std::int32_t smoothFirst(std::int32_t s) { return s; } // Q12 x 16 = Q16
    static std::int32_t smoothSecond(std::int32_t s) { return (s + 8) >> 4; }
    static std::int32_t derivative(std::int32_t s) { return (s + 4) >> 3; }
    static std::int32_t down(std::int32_t s) { return (s + 2) >> 2; }
    static std::int32_t box(std::int32_t s)
    {
        return std::int32_t((std::int64_t(s) * 52429 + (1 << 17)) >> 18); // / 5
    }
    static std::int32_t upFinish(std::int32_t s) { return (s + 4) >> 3; }
    static std::int32_t pixels(float px) { return std::int32_t(std::lround(px * (1 << flowBits))); }
    static float toPixels(std::int32_t q) { return float(q) * (1.0f / (1 << flowBits)); }
    static std::int64_t gamma(float g) { return std::llround(double(g) * 4294967296.0); }
    using Flux = std::int64_t;
    struct Step {
        std::int64_t recip; // round(2^16 / n)
        explicit Step(int n) : recip((65536 + n / 2) / n) {}
        // flux: velocity times difference, Q20
        std::int32_t operator()(std::int32_t q, std::int64_t flux) const
        {
            const std::int64_t p = flux * recip; // Q20 * Q16
            return q - std::int32_t((p + (std::int64_t(1) << 25)) >> 26);
        }
    };
    static std::int64_t roundDiv(std::int64_t num, std::int64_t den)
    {
        return num >= 0 ? (2 * num + den) / (2 * den) : -((-2 * num + den) / (2 * den));
    }
    static void update(std::int32_t gx, std::int32_t gy, std::int32_t r, std::int64_t gamma,
                       std::int32_t max, std::int32_t& u, std::int32_t& v)
    {
        const std::int64_t den = gamma + std::int64_t(gx) * gx + std::int64_t(gy) * gy; // Q32
        if (den <= 0)
            return;
        const std::int64_t num = std::int64_t(r) << flowBits; // Q26
        const std::int64_t nu = u + roundDiv(num * gx, den), nv = v + roundDiv(num * gy, den);
        u = std::int32_t(std::clamp<std::int64_t>(nu, -max, max));
        v = std::int32_t(std::clamp<std::int64_t>(nv, -max, max));
    }
    static std::int32_t clampFlow(std::int32_t q, std::int32_t max) { return std::min(std::max(q, -max), max); }
    static std::int32_t bilinear(const Plane<std::int32_t>& p, int x, int y, std::int32_t dx, std::int32_t dy)
    {
        const std::int32_t sx = (x << flowBits) - dx, sy = (y << flowBits) - dy;
        const int ix = sx >> flowBits, iy = sy >> flowBits;
        const std::int64_t fx = (sx & ((1 << flowBits) - 1)) >> (flowBits - 8);
        const std::int64_t fy = (sy & ((1 << flowBits) - 1)) >> (flowBits - 8);
        const int x0 = std::clamp(ix, 0, p.width - 1), x1 = std::clamp(ix + 1, 0, p.width - 1);
        const int y0 = std::clamp(iy, 0, p.height - 1), y1 = std::clamp(iy + 1, 0, p.height - 1);
        const std::int32_t* r0 = p.row(y0);
        const std::int32_t* r1 = p.row(y1);
        const std::int64_t s = (r0[x0] * (256 - fx) + r0[x1] * fx) * (256 - fy) +
                               (r1[x0] * (256 - fx) + r1[x1] * fx) * fy;
        return std::int32_t((s + (1 << 15)) >> 16);
    }
};

// ---------------------------------------------------------------------------
// Rows split over a fixed set of worker threads that wait on a barrier
// between jobs, so a pass costs no thread creation.
class RowPool {
public:
    explicit RowPool(int threads) : count_(std::max(threads, 1))
    {
        if (count_ == 1)
            return;
        start_ = std::make_unique<std::barrier<>>(count_);
        finish_ = std::make_unique<std::barrier<>>(count_);
        for (int t = 1; t < count_; ++t)
            workers_.emplace_back([this, t] {
                for (;;) {
                    start_->arrive_and_wait();
                    if (quit_)
                        return;
                    runSlice(t);
                    finish_->arrive_and_wait();
                }
            });
    }
    RowPool(const RowPool&) = delete;
    RowPool& operator=(const RowPool&) = delete;
    ~RowPool()
    {
        if (count_ == 1)
            return;
        quit_ = true;
        start_->arrive_and_wait();
        for (auto& w : workers_)
            w.join();
    }

    // fn(y0, y1) over [0, rows) in count_ slices.
    void run(int rows, const std::function<void(int, int)>& fn)
    {
        if (count_ == 1 || rows < 4 * count_) {
            fn(0, rows);
            return;
        }
        rows_ = rows;
        fn_ = &fn;
        start_->arrive_and_wait();
        runSlice(0);
        finish_->arrive_and_wait();
    }

private:
    void runSlice(int t) { (*fn_)(rows_ * t / count_, rows_ * (t + 1) / count_); }

    int count_;
    int rows_ = 0;
    const std::function<void(int, int)>* fn_ = nullptr;
    bool quit_ = false;
    std::unique_ptr<std::barrier<>> start_, finish_;
    std::vector<std::jthread> workers_;
};

// ---------------------------------------------------------------------------
// Separable passes. Horizontal passes copy a row into a clamped, padded line
// so the inner loop is branch-free; vertical passes combine whole rows.

template <typename T, typename Norm, std::size_t N>
void horizontal(RowPool& pool, const Plane<T>& in, Plane<T>& out, const std::array<int, N>& taps, Norm norm)
{
    constexpr int r = int(N / 2);
    const int w = in.width;
    if (out.width != w || out.height != in.height)
        out = Plane<T>(w, in.height);
    pool.run(in.height, [&](int y0, int y1) {
        std::vector<T> line(std::size_t(w) + 2 * r);
        for (int y = y0; y < y1; ++y) {
            const T* src = in.row(y);
            for (int i = 0; i < r; ++i) {
                line[std::size_t(i)] = src[0]; // clamp to edge
                line[std::size_t(w + r + i)] = src[w - 1];
            }
            std::copy(src, src + w, line.begin() + r);
            T* dst = out.row(y);
            const T* l = line.data();
            for (int x = 0; x < w; ++x) {
                typename Arith<T>::Acc s = 0;
                for (int k = 0; k < int(N); ++k)
                    s += T(taps[std::size_t(k)]) * l[x + k];
                dst[x] = norm(s);
            }
        }
    });
}

template <typename T, typename Norm, std::size_t N>
void vertical(RowPool& pool, const Plane<T>& in, Plane<T>& out, const std::array<int, N>& taps, Norm norm)
{
    constexpr int r = int(N / 2);
    const int w = in.width, h = in.height;
    if (out.width != w || out.height != h)
        out = Plane<T>(w, h);
    pool.run(h, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            std::array<const T*, N> rows;
            for (int k = 0; k < int(N); ++k)
                rows[std::size_t(k)] = in.row(std::clamp(y + k - r, 0, h - 1));
            T* dst = out.row(y);
            for (int x = 0; x < w; ++x) {
                typename Arith<T>::Acc s = 0;
                for (int k = 0; k < int(N); ++k)
                    s += T(taps[std::size_t(k)]) * rows[std::size_t(k)][x];
                dst[x] = norm(s);
            }
        }
    });
}

// One row of an upwind pass over [x0, x1): the backward difference (stride d)
// for positive velocity, the forward one for negative, written branch-free as
// max(c,0)*back + min(c,0)*fwd. Restrict pointers and a by-value step let the
// loop vectorise (c may be qu or qv: they are only read).
template <typename T, typename Step>
void upwindRow(const T* __restrict qu, const T* __restrict qv, const T* __restrict c, T* __restrict pu,
               T* __restrict pv, std::ptrdiff_t d, int x0, int x1, const Step step)
{
    using F = typename Arith<T>::Flux;
    for (int x = x0; x < x1; ++x) {
        const T cp = std::max(c[x], T(0)), cn = std::min(c[x], T(0));
        pu[x] = step(qu[x], F(cp) * F(qu[x] - qu[x - d]) + F(cn) * F(qu[x + d] - qu[x]));
        pv[x] = step(qv[x], F(cp) * F(qv[x] - qv[x - d]) + F(cn) * F(qv[x + d] - qv[x]));
    }
}

// Scratch of updateRowFloat, one row long.
struct GatherRows {
    explicit GatherRows(int w)
        : ix(std::size_t(w)), iy(std::size_t(w)), fx(std::size_t(w)), fy(std::size_t(w)), pu(std::size_t(w)),
          pv(std::size_t(w)), q(4 * std::size_t(w))
    {
    }
    std::vector<int> ix, iy;
    std::vector<float> fx, fy, pu, pv, q;
};

// The float update of one row in three sweeps, two of them vectorised: the
// prior (base + delta on finer levels) with the fetch positions and bilinear
// weights; the scalar gather of the four neighbours of A0_old (edges clamp);
// the blend, the closed form and the delta (or flow) written back. Without
// Delta, (u, v) is the flow itself and the base is not read.
template <bool Delta>
void updateRowFloat(const Plane<float>& old, int y, const float* __restrict a0, const float* __restrict gx,
                    const float* __restrict gy, const float* __restrict baseU, const float* __restrict baseV,
                    float* __restrict u, float* __restrict v, float gamma, float max, GatherRows& g)
{
    const int w = old.width, h = old.height;
    int* __restrict index = g.ix.data();
    int* __restrict iys = g.iy.data();
    float* __restrict fx = g.fx.data();
    float* __restrict fy = g.fy.data();
    float* __restrict pu = g.pu.data();
    float* __restrict pv = g.pv.data();
    float* __restrict q = g.q.data();
    const float fy0 = float(y);
    for (int x = 0; x < w; ++x) {
        pu[x] = Delta ? baseU[x] + u[x] : u[x];
        pv[x] = Delta ? baseV[x] + v[x] : v[x];
    }
    for (int x = 0; x < w; ++x) {
        const float sx = float(x) - pu[x], sy = fy0 - pv[x];
        const int ix = int(sx + 256.0f) - 256, iy = int(sy + 256.0f) - 256; // floor: |flow| < 256
        fx[x] = sx - float(ix);
        fy[x] = sy - float(iy);
        index[x] = ix;
        iys[x] = iy;
    }
    const float* base = old.data.data();
    for (int x = 0; x < w; ++x) {
        const int ix = index[x], iy = iys[x];
        float* d = q + 4 * std::size_t(x);
        if (ix >= 0 && iy >= 0 && ix < w - 1 && iy < h - 1) [[likely]] {
            const float* p = base + std::size_t(iy) * w + ix;
            d[0] = p[0];
            d[1] = p[1];
            d[2] = p[w];
            d[3] = p[w + 1];
        } else {
            const int x0 = std::clamp(ix, 0, w - 1), x1 = std::clamp(ix + 1, 0, w - 1);
            const int y0 = std::clamp(iy, 0, h - 1), y1 = std::clamp(iy + 1, 0, h - 1);
            d[0] = old.at(x0, y0);
            d[1] = old.at(x1, y0);
            d[2] = old.at(x0, y1);
            d[3] = old.at(x1, y1);
        }
    }
    for (int x = 0; x < w; ++x) {
        const float* d = q + 4 * std::size_t(x);
        const float top = d[0] + fx[x] * (d[1] - d[0]), bottom = d[2] + fx[x] * (d[3] - d[2]);
        const float r = top + fy[x] * (bottom - top) - a0[x];
        float nu = pu[x], nv = pv[x];
        Arith<float>::update(gx[x], gy[x], r, gamma, max, nu, nv);
        u[x] = Delta ? nu - baseU[x] : nu;
        v[x] = Delta ? nv - baseV[x] : nv;
    }
}

template <typename T> void addRow(const T* __restrict a, const T* __restrict b, T* __restrict out, int n)
{
    for (int x = 0; x < n; ++x)
        out[x] = a[x] + b[x];
}
template <typename T> void subtractRow(const T* __restrict a, const T* __restrict b, T* __restrict out, int n)
{
    for (int x = 0; x < n; ++x)
        out[x] = a[x] - b[x];
}

// The closed-form update over one row, restrict pointers so it vectorises.
template <typename T, typename G>
void updateRow(const T* __restrict gx, const T* __restrict gy, const T* __restrict r, T* __restrict u,
               T* __restrict v, int n, const G gamma, const T max)
{
    for (int x = 0; x < n; ++x)
        Arith<T>::update(gx[x], gy[x], r[x], gamma, max, u[x], v[x]);
}

// One pass of the separable 5x5 box filter of the float variant over both
// flow components in one sweep per output row: the vertical sum of five rows
// into a padded line (edges clamp), then the horizontal sum along it. The
// fixed-point variant keeps the two rounded passes of the IP datapath.
void boxSmoothFloat(RowPool& pool, const Plane<float>& inU, const Plane<float>& inV, Plane<float>& outU,
                    Plane<float>& outV)
{
    const int w = inU.width, h = inU.height;
    pool.run(h, [&](int y0, int y1) {
        std::vector<float> buffer(std::size_t(w) + 4);
        for (int y = y0; y < y1; ++y) {
            const int ya = std::max(y - 2, 0), yb = std::max(y - 1, 0), yc = std::min(y + 1, h - 1),
                      yd = std::min(y + 2, h - 1);
            for (int c = 0; c < 2; ++c) {
                const Plane<float>& in = c ? inV : inU;
                const float* __restrict r0 = in.row(ya);
                const float* __restrict r1 = in.row(yb);
                const float* __restrict r2 = in.row(y);
                const float* __restrict r3 = in.row(yc);
                const float* __restrict r4 = in.row(yd);
                float* l = buffer.data() + 2;
                for (int x = 0; x < w; ++x)
                    l[x] = r0[x] + r1[x] + r2[x] + r3[x] + r4[x];
                l[-2] = l[-1] = l[0];
                l[w] = l[w + 1] = l[w - 1];
                float* __restrict dst = (c ? outV : outU).row(y);
                const float* b = buffer.data(); // the line l wrote: not restrict
                for (int x = 0; x < w; ++x)
                    dst[x] = (b[x] + b[x + 1] + b[x + 2] + b[x + 3] + b[x + 4]) * (1.0f / 25.0f);
            }
        }
    });
}

// The float image model in one sweep per output row: the vertical smoothing
// and derivative of five input rows into two padded lines (edges clamp), then
// the horizontal filters along them: A0 = Sx(Sy I), Ax = Dx(Sy I), Ay = Sx(Dy I).
void imageModelFloat(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax, Plane<float>& ay)
{
    const int w = in.width, h = in.height;
    pool.run(h, [&](int y0, int y1) {
        std::vector<float> smoothLine(std::size_t(w) + 4), derivLine(std::size_t(w) + 4);
        for (int y = y0; y < y1; ++y) {
            const float* __restrict r0 = in.row(std::clamp(y - 2, 0, h - 1));
            const float* __restrict r1 = in.row(std::clamp(y - 1, 0, h - 1));
            const float* __restrict r2 = in.row(y);
            const float* __restrict r3 = in.row(std::min(y + 1, h - 1));
            const float* __restrict r4 = in.row(std::min(y + 2, h - 1));
            float* __restrict sl = smoothLine.data() + 2;
            float* __restrict dl = derivLine.data() + 2;
            for (int x = 0; x < w; ++x) {
                sl[x] = (r0[x] + r4[x]) + 4.0f * (r1[x] + r3[x]) + 6.0f * r2[x];
                dl[x] = (r4[x] - r0[x]) + 2.0f * (r3[x] - r1[x]);
            }
            sl[-2] = sl[-1] = sl[0];
            sl[w] = sl[w + 1] = sl[w - 1];
            dl[-2] = dl[-1] = dl[0];
            dl[w] = dl[w + 1] = dl[w - 1];
            const float* s = smoothLine.data();
            const float* d = derivLine.data();
            float* __restrict o0 = a0.row(y);
            float* __restrict ox = ax.row(y);
            float* __restrict oy = ay.row(y);
            for (int x = 0; x < w; ++x) {
                o0[x] = ((s[x] + s[x + 4]) + 4.0f * (s[x + 1] + s[x + 3]) + 6.0f * s[x + 2]) * (1.0f / 256.0f);
                ox[x] = ((s[x + 4] - s[x]) + 2.0f * (s[x + 3] - s[x + 1])) * (1.0f / 128.0f);
                oy[x] = ((d[x] + d[x + 4]) + 4.0f * (d[x + 1] + d[x + 3]) + 6.0f * d[x + 2]) * (1.0f / 128.0f);
            }
        }
    });
}

constexpr std::array<int, 5> smoothTaps{1, 4, 6, 4, 1};
constexpr std::array<int, 5> derivativeTaps{-1, -2, 0, 2, 1};
constexpr std::array<int, 5> boxTaps{1, 1, 1, 1, 1};

// [1/4 1/2 1/4] blur and decimation by two in both directions (edges clamp):
// a vertical pass over three input rows, then the horizontal pass at even columns.
template <typename T> void downsample(RowPool& pool, const Plane<T>& in, Plane<T>& out)
{
    pool.run(out.height, [&](int y0, int y1) {
        std::vector<T> line(std::size_t(in.width) + 1);
        for (int y = y0; y < y1; ++y) {
            const T* r0 = in.row(std::max(2 * y - 1, 0));
            const T* r1 = in.row(std::min(2 * y, in.height - 1));
            const T* r2 = in.row(std::min(2 * y + 1, in.height - 1));
            for (int x = 0; x < in.width; ++x)
                line[std::size_t(x)] = Arith<T>::down(r0[x] + 2 * r1[x] + r2[x]);
            line[std::size_t(in.width)] = line[std::size_t(in.width - 1)];
            T* dst = out.row(y);
            dst[0] = Arith<T>::down(line[0] + 2 * line[0] + line[1]);
            for (int x = 1; x < out.width; ++x)
                dst[x] = Arith<T>::down(line[std::size_t(2 * x - 1)] + 2 * line[std::size_t(2 * x)] +
                                        line[std::size_t(2 * x + 1)]);
        }
    });
}

// Bilinear x2 up-sampling of a flow component, values doubled and clamped to
// +-max: fine pixel x
// sits at coarse (x + 0.5) / 2 - 0.5, i.e. taps 3/4 and 1/4 (9 3 3 1 / 16).
template <typename T> void upsampleFlow(RowPool& pool, const Plane<T>& in, Plane<T>& out, T max)
{
    pool.run(out.height, [&](int y0, int y1) {
        const int cw = in.width;
        std::vector<T> line(std::size_t(cw) + 2);
        for (int y = y0; y < y1; ++y) {
            const int cy = std::min(y / 2, in.height - 1);
            const int ny = std::clamp(y % 2 ? y / 2 + 1 : y / 2 - 1, 0, in.height - 1);
            const T* r0 = in.row(cy);
            const T* r1 = in.row(ny);
            T* l = line.data() + 1; // l[-1] and l[cw] clamp to the edge
            for (int x = 0; x < cw; ++x)
                l[x] = 3 * r0[x] + r1[x];
            l[-1] = l[0];
            l[cw] = l[cw - 1];
            T* dst = out.row(y);
            const int pairs = std::min(out.width / 2, cw);
            for (int i = 0; i < pairs; ++i) {
                dst[2 * i] = Arith<T>::clampFlow(Arith<T>::upFinish(3 * l[i] + l[i - 1]), max);
                dst[2 * i + 1] = Arith<T>::clampFlow(Arith<T>::upFinish(3 * l[i] + l[i + 1]), max);
            }
            for (int x = 2 * pairs; x < out.width; ++x) // odd fine width: the last column clamps
                dst[x] = Arith<T>::clampFlow(Arith<T>::upFinish(3 * l[cw - 1] + l[cw - 1]), max);
        }
    });
}

} // namespace

// ---------------------------------------------------------------------------

Params Params::forMaxflow(float maxflow, int levels)
{
    Params p;
    for (int l = 0; l < levels; ++l) {
        const bool coarsest = l == levels - 1;
        LevelParams lp;
        lp.gamma = (coarsest ? 250.0f : 100.0f) / (255.0f * 255.0f);
        lp.smoothIterations = coarsest ? 2 : 3;
        lp.maxflow = maxflow / float(1 << l);
        p.levels.push_back(lp);
    }
    return p;
}

Status validate(const Params& params, int width, int height)
{
    if (params.levels.empty() || params.levels.size() > 6)
        return fail(Errc::invalid_argument, "flow: levels must be 1 to 6, got " +
                                                std::to_string(params.levels.size()));
    if (params.threads < 1 || params.threads > 64)
        return fail(Errc::invalid_argument, "flow: threads must be 1 to 64, got " + std::to_string(params.threads));
    if (params.iterations < 1 || params.iterations > 32)
        return fail(Errc::invalid_argument, "flow: iterations must be 1 to 32, got " +
                                                std::to_string(params.iterations));
    if (params.finestLevel < 0 || params.finestLevel >= int(params.levels.size()))
        return fail(Errc::invalid_argument, "flow: finestLevel must be 0 to " +
                                                std::to_string(params.levels.size() - 1) + " for " +
                                                std::to_string(params.levels.size()) + " levels, got " +
                                                std::to_string(params.finestLevel));
    if (params.border < 0 || params.border > 16)
        return fail(Errc::invalid_argument, "flow: border must be 0 to 16 pixels, got " +
                                                std::to_string(params.border));
    const int minSide = 8 << (params.levels.size() - 1);
    if (width < minSide || height < minSide || width > 8192 || height > 8192)
        return fail(Errc::invalid_argument, "flow: image " + std::to_string(width) + "x" +
                                                std::to_string(height) + " is outside " +
                                                std::to_string(minSide) + ".." + "8192 for " +
                                                std::to_string(params.levels.size()) + " levels");
    for (std::size_t l = 0; l < params.levels.size(); ++l) {
        const LevelParams& lp = params.levels[l];
        const std::string at = "flow: level " + std::to_string(l) + ": ";
        if (!(lp.gamma > 0.0f) || !std::isfinite(lp.gamma))
            return fail(Errc::invalid_argument, at + "gamma must be positive, got " + std::to_string(lp.gamma));
        if (lp.smoothIterations < 0 || lp.smoothIterations > 16)
            return fail(Errc::invalid_argument, at + "smoothIterations must be 0 to 16, got " +
                                                    std::to_string(lp.smoothIterations));
        if (!(lp.maxflow > 0.0f) || lp.maxflow > 64.0f)
            return fail(Errc::invalid_argument, at + "maxflow must be in (0, 64] pixels, got " +
                                                    std::to_string(lp.maxflow));
    }
    return ok();
}

template <typename T> struct BasicFlowFilter<T>::State {
    using A = Arith<T>;

    // Every buffer is allocated once in create(); a frame allocates nothing.
    struct Level {
        int w = 0, h = 0;
        LevelParams params;
        int substeps = 1;
        T maxflow{};
        decltype(A::gamma(1.0f)) gamma{};
        Plane<T> intensity;
        Plane<T> a0, ax, ay, a0Old;
        Plane<T> flowU, flowV;   // total flow at this level (the coarsest's filter state)
        Plane<T> du, dv;         // finer levels: delta against the up-sampled coarser flow
        Plane<T> baseU, baseV;   // finer levels: the up-sampled coarser flow
        Plane<T> tA, tB;         // scratch of the separable passes
    };

    int width = 0, height = 0;
    Params params;
    std::vector<Level> levels;
    std::uint64_t frames = 0;
    RowPool pool;

    explicit State(int threads) : pool(threads) {}

    void imageModel(Level& L)
    {
        // A0 = Sx Sy I, Ax = Dx Sy I, Ay = Dy Sx I
        if constexpr (std::is_floating_point_v<T>) {
            imageModelFloat(pool, L.intensity, L.a0, L.ax, L.ay);
            return;
        }
        horizontal(pool, L.intensity, L.tA, smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        vertical(pool, L.intensity, L.tB, smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        vertical(pool, L.tA, L.a0, smoothTaps, [](auto s) { return A::smoothSecond(T(s)); });
        horizontal(pool, L.tB, L.ax, derivativeTaps, [](auto s) { return A::derivative(T(s)); });
        vertical(pool, L.tA, L.ay, derivativeTaps, [](auto s) { return A::derivative(T(s)); });
    }

    // One upwind pass of (iu, iv) along x (dy = 0) or y (dy = 1) by velocity
    // `vel` (null: iu for x, iv for y, the flow's own transport) into (ou, ov).
    // Pixels within `e` of an edge are copied unchanged.
    void upwindPass(const Plane<T>& iu, const Plane<T>& iv, const Plane<T>* vel, bool alongY,
                    Plane<T>& ou, Plane<T>& ov, const typename A::Step& step)
    {
        const int w = iu.width, h = iu.height, e = std::max(params.border, 1);
        const std::ptrdiff_t d = alongY ? w : 1;
        pool.run(h, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y) {
                const T* qu = iu.row(y);
                const T* qv = iv.row(y);
                T* pu = ou.row(y);
                T* pv = ov.row(y);
                if (y < e || y >= h - e || w <= 2 * e) {
                    std::copy(qu, qu + w, pu);
                    std::copy(qv, qv + w, pv);
                    continue;
                }
                const T* c = vel ? vel->row(y) : alongY ? qv : qu;
                for (int x = 0; x < e; ++x) {
                    pu[x] = qu[x];
                    pv[x] = qv[x];
                    pu[w - 1 - x] = qu[w - 1 - x];
                    pv[w - 1 - x] = qv[w - 1 - x];
                }
                upwindRow(qu, qv, c, pu, pv, d, e, w - e, step);
            }
        });
    }

    // Upwind transport of (pu, pv) by velocity (vu, vv) over one frame in
    // `substeps` steps of dt = 1/substeps, X then Y pass per step. Without a
    // velocity the flow transports itself (Burgers).
    void propagate(Level& L, Plane<T>& pu, Plane<T>& pv, const Plane<T>* vu, const Plane<T>* vv)
    {
        const typename A::Step step(L.substeps);
        for (int s = 0; s < L.substeps; ++s) {
            upwindPass(pu, pv, vu, false, L.tA, L.tB, step);
            upwindPass(L.tA, L.tB, vv, true, pu, pv, step);
        }
    }

    // Prior (u, v) in, posterior out: w = w_p + g r / (gamma + |g|^2) with the
    // residual r = A0_old(x - w_p) - A0_new(x), the exact form of
    // Y_t - g.w_p of the closed-form 2x2 solve. With a base (finer levels),
    // (u, v) is the delta: the prior is base + delta and the delta is updated.
    void update(Level& L, Plane<T>& u, Plane<T>& v, const Plane<T>* baseU, const Plane<T>* baseV)
    {
        // per row: the prior, the residuals by bilinear fetch (a gather), then
        // the closed form over the row (vectorised)
        pool.run(L.h, [&](int y0, int y1) {
            if constexpr (std::is_floating_point_v<T>) {
                GatherRows rows(L.w);
                for (int y = y0; y < y1; ++y)
                    if (baseU)
                        updateRowFloat<true>(L.a0Old, y, L.a0.row(y), L.ax.row(y), L.ay.row(y), baseU->row(y),
                                             baseV->row(y), u.row(y), v.row(y), L.gamma, L.maxflow, rows);
                    else
                        updateRowFloat<false>(L.a0Old, y, L.a0.row(y), L.ax.row(y), L.ay.row(y), nullptr, nullptr,
                                              u.row(y), v.row(y), L.gamma, L.maxflow, rows);
            } else {
            std::vector<T> residual(std::size_t(L.w)), rowU(std::size_t(L.w)), rowV(std::size_t(L.w));
            for (int y = y0; y < y1; ++y) {
                T* du = u.row(y);
                T* dv = v.row(y);
                T* pu = du;
                T* pv = dv;
                if (baseU) {
                    pu = rowU.data();
                    pv = rowV.data();
                    addRow(baseU->row(y), du, pu, L.w);
                    addRow(baseV->row(y), dv, pv, L.w);
                }
                const T* a0 = L.a0.row(y);
                T* r = residual.data();
                for (int x = 0; x < L.w; ++x)
                    r[x] = A::bilinear(L.a0Old, x, y, pu[x], pv[x]) - a0[x];
                updateRow(L.ax.row(y), L.ay.row(y), r, pu, pv, L.w, L.gamma, L.maxflow);
                if (baseU) {
                    subtractRow(pu, baseU->row(y), du, L.w);
                    subtractRow(pv, baseV->row(y), dv, L.w);
                }
            }
            }
        });
    }

    void smooth(Level& L, Plane<T>& u, Plane<T>& v)
    {
        if constexpr (std::is_floating_point_v<T>) {
            for (int i = 0; i < L.params.smoothIterations; ++i) {
                boxSmoothFloat(pool, u, v, L.tA, L.tB);
                std::swap(u.data, L.tA.data);
                std::swap(v.data, L.tB.data);
            }
            return;
        }
        for (Plane<T>* p : {&u, &v})
            for (int i = 0; i < L.params.smoothIterations; ++i) {
                horizontal(pool, *p, L.tA, boxTaps, [](auto s) { return A::box(T(s)); });
                vertical(pool, L.tA, *p, boxTaps, [](auto s) { return A::box(T(s)); });
            }
    }

    void runCoarsest(Level& L, bool newFrame)
    {
        if (newFrame)
            propagate(L, L.flowU, L.flowV, nullptr, nullptr);
        update(L, L.flowU, L.flowV, nullptr, nullptr);
        smooth(L, L.flowU, L.flowV);
    }

    void runFiner(Level& L, const Level& coarse, bool newFrame)
    {
        upsampleFlow(pool, coarse.flowU, L.baseU, L.maxflow);
        upsampleFlow(pool, coarse.flowV, L.baseV, L.maxflow);
        if (newFrame && params.propagateDeltas)
            propagate(L, L.du, L.dv, &L.baseU, &L.baseV);
        update(L, L.du, L.dv, &L.baseU, &L.baseV);
        smooth(L, L.du, L.dv);
        const std::size_t n = L.baseU.data.size();
        const T* bu = L.baseU.data.data();
        const T* bv = L.baseV.data.data();
        const T* du = L.du.data.data();
        const T* dv = L.dv.data.data();
        T* fu = L.flowU.data.data();
        T* fv = L.flowV.data.data();
        for (std::size_t i = 0; i < n; ++i) {
            fu[i] = A::clampFlow(bu[i] + du[i], L.maxflow);
            fv[i] = A::clampFlow(bv[i] + dv[i], L.maxflow);
        }
    }
};

template <typename T>
Result<BasicFlowFilter<T>> BasicFlowFilter<T>::create(int width, int height, Params params)
{
    if (auto s = validate(params, width, height); !s)
        return fail(s.error());
    auto state = std::make_unique<State>(params.threads);
    state->width = width;
    state->height = height;
    int w = width, h = height;
    for (const LevelParams& lp : params.levels) {
        typename State::Level L;
        L.w = w;
        L.h = h;
        L.params = lp;
        L.substeps = std::max(1, int(std::ceil(lp.maxflow)));
        L.maxflow = Arith<T>::pixels(lp.maxflow);
        L.gamma = Arith<T>::gamma(lp.gamma);
        for (Plane<T>* p : {&L.intensity, &L.a0, &L.ax, &L.ay, &L.a0Old, &L.flowU, &L.flowV, &L.du,
                            &L.dv, &L.baseU, &L.baseV, &L.tA, &L.tB})
            *p = Plane<T>(w, h);
        state->levels.push_back(std::move(L));
        w /= 2;
        h /= 2;
    }
    state->params = std::move(params);
    return BasicFlowFilter(std::move(state));
}

template <typename T> BasicFlowFilter<T>::BasicFlowFilter(std::unique_ptr<State> state) : state_(std::move(state)) {}
template <typename T> BasicFlowFilter<T>::BasicFlowFilter(BasicFlowFilter&&) noexcept = default;
template <typename T> BasicFlowFilter<T>& BasicFlowFilter<T>::operator=(BasicFlowFilter&&) noexcept = default;
template <typename T> BasicFlowFilter<T>::~BasicFlowFilter() = default;

template <typename T> Status BasicFlowFilter<T>::push(std::span<const std::uint8_t> grey, std::size_t stride)
{
    State& s = *state_;
    if (stride < std::size_t(s.width) || grey.size() < stride * std::size_t(s.height - 1) + std::size_t(s.width))
        return fail(Errc::invalid_argument, "flow: frame of " + std::to_string(grey.size()) +
                                                " bytes with stride " + std::to_string(stride) +
                                                " cannot hold " + std::to_string(s.width) + "x" +
                                                std::to_string(s.height) + " grey pixels");
    auto& L0 = s.levels[0];
    for (int y = 0; y < s.height; ++y) {
        const std::uint8_t* src = grey.data() + std::size_t(y) * stride;
        T* dst = L0.intensity.row(y);
        for (int x = 0; x < s.width; ++x)
            dst[x] = Arith<T>::fromU8(src[x]);
    }
    for (std::size_t l = 1; l < s.levels.size(); ++l)
        downsample(s.pool, s.levels[l - 1].intensity, s.levels[l].intensity);
    const std::size_t finest = std::size_t(s.params.finestLevel);
    for (std::size_t l = finest; l < s.levels.size(); ++l)
        s.imageModel(s.levels[l]);

    for (int it = 0; s.frames > 0 && it < s.params.iterations; ++it) {
        s.runCoarsest(s.levels.back(), it == 0);
        for (std::size_t l = s.levels.size() - 1; l-- > finest;)
            s.runFiner(s.levels[l], s.levels[l + 1], it == 0);
    }
    for (std::size_t l = finest; s.frames > 0 && l-- > 0;) { // below the finest level: up-sampled only
        auto& L = s.levels[l];
        upsampleFlow(s.pool, s.levels[l + 1].flowU, L.flowU, L.maxflow);
        upsampleFlow(s.pool, s.levels[l + 1].flowV, L.flowV, L.maxflow);
    }
    for (auto& L : s.levels)
        std::swap(L.a0Old, L.a0);
    ++s.frames;
    return ok();
}

template <typename T> FlowField BasicFlowFilter<T>::flow() const
{
    const auto& L = state_->levels[0];
    FlowField f{Plane<float>(L.w, L.h), Plane<float>(L.w, L.h)};
    for (std::size_t i = 0; i < f.u.data.size(); ++i) {
        f.u.data[i] = Arith<T>::toPixels(L.flowU.data[i]);
        f.v.data[i] = Arith<T>::toPixels(L.flowV.data[i]);
    }
    return f;
}

template <typename T> const Plane<T>& BasicFlowFilter<T>::flowU() const { return state_->levels[0].flowU; }
template <typename T> const Plane<T>& BasicFlowFilter<T>::flowV() const { return state_->levels[0].flowV; }
template <typename T> int BasicFlowFilter<T>::width() const { return state_->width; }
template <typename T> int BasicFlowFilter<T>::height() const { return state_->height; }
template <typename T> const Params& BasicFlowFilter<T>::params() const { return state_->params; }
template <typename T> std::uint64_t BasicFlowFilter<T>::frames() const { return state_->frames; }

template class BasicFlowFilter<float>;
template class BasicFlowFilter<std::int32_t>;

std::vector<float> warpBackward(std::span<const float> image, int width, int height, const FlowField& flow)
{
    Plane<float> in(width, height);
    std::copy(image.begin(), image.begin() + std::ptrdiff_t(in.data.size()), in.data.begin());
    std::vector<float> out(in.data.size());
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            out[std::size_t(y) * width + x] = Arith<float>::bilinear(in, x, y, flow.u.at(x, y), flow.v.at(x, y));
    return out;
}

} // namespace camhead::flow
