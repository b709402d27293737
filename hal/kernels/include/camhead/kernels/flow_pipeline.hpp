// The flow-filter pipeline written once over an arithmetic policy: image
// pyramid, propagation, update, smoothing. camhead_flow_kernel instantiates it
// with FixedFlowArith (the flow IP's datapath, FixedFlowKernel); firmware/flow
// with its float reference policy. A policy A gives the types Acc and Flux, the
// normalisations (fromU8, smoothFirst, smoothSecond, derivative, down, box,
// upFinish), pixels, gamma, Step, update, clampFlow and bilinear; with
// A::fusedPasses it also gives its own row kernels in place of the generic
// separable passes below: imageModel, and updateSmooth, which runs a level's
// update, its smoothing and (finer levels) its total flow in one pass.
#pragma once

#include "camhead/kernels/flow_fixed.hpp"

#include <algorithm>
#include <array>
#include <barrier>
#include <cmath>
#include <functional>
#include <string>
#include <thread>
#include <type_traits>

namespace camhead::kernels {

// ---------------------------------------------------------------------------
// The fixed-point arithmetic of the flow IP (formats in flow_fixed.hpp).
struct FixedFlowArith {
    static constexpr bool fusedPasses = false; // the IP's separate rounded passes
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

namespace detail {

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

template <typename A, typename T, typename Norm, std::size_t N>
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
                typename A::Acc s = 0;
                for (int k = 0; k < int(N); ++k)
                    s += T(taps[std::size_t(k)]) * l[x + k];
                dst[x] = norm(s);
            }
        }
    });
}

template <typename A, typename T, typename Norm, std::size_t N>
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
                typename A::Acc s = 0;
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
template <typename A, typename T, typename Step>
void upwindRow(const T* __restrict qu, const T* __restrict qv, const T* __restrict c, T* __restrict pu,
               T* __restrict pv, std::ptrdiff_t d, int x0, int x1, const Step step)
{
    using F = typename A::Flux;
    for (int x = x0; x < x1; ++x) {
        const T cp = std::max(c[x], T(0)), cn = std::min(c[x], T(0));
        pu[x] = step(qu[x], F(cp) * F(qu[x] - qu[x - d]) + F(cn) * F(qu[x + d] - qu[x]));
        pv[x] = step(qv[x], F(cp) * F(qv[x] - qv[x - d]) + F(cn) * F(qv[x + d] - qv[x]));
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
template <typename A, typename T, typename G>
void updateRow(const T* __restrict gx, const T* __restrict gy, const T* __restrict r, T* __restrict u,
               T* __restrict v, int n, const G gamma, const T max)
{
    for (int x = 0; x < n; ++x)
        A::update(gx[x], gy[x], r[x], gamma, max, u[x], v[x]);
}

inline constexpr std::array<int, 5> smoothTaps{1, 4, 6, 4, 1};
inline constexpr std::array<int, 5> derivativeTaps{-1, -2, 0, 2, 1};
inline constexpr std::array<int, 5> boxTaps{1, 1, 1, 1, 1};

// [1/4 1/2 1/4] blur and decimation by two in both directions (edges clamp):
// a vertical pass over three input rows, then the horizontal pass at even columns.
template <typename A, typename T> void downsample(RowPool& pool, const Plane<T>& in, Plane<T>& out)
{
    pool.run(out.height, [&](int y0, int y1) {
        std::vector<T> line(std::size_t(in.width) + 1);
        for (int y = y0; y < y1; ++y) {
            const T* r0 = in.row(std::max(2 * y - 1, 0));
            const T* r1 = in.row(std::min(2 * y, in.height - 1));
            const T* r2 = in.row(std::min(2 * y + 1, in.height - 1));
            for (int x = 0; x < in.width; ++x)
                line[std::size_t(x)] = A::down(r0[x] + 2 * r1[x] + r2[x]);
            line[std::size_t(in.width)] = line[std::size_t(in.width - 1)];
            T* dst = out.row(y);
            dst[0] = A::down(line[0] + 2 * line[0] + line[1]);
            for (int x = 1; x < out.width; ++x)
                dst[x] = A::down(line[std::size_t(2 * x - 1)] + 2 * line[std::size_t(2 * x)] +
                                        line[std::size_t(2 * x + 1)]);
        }
    });
}

// Bilinear x2 up-sampling of a flow component, values doubled and clamped to
// +-max: fine pixel x
// sits at coarse (x + 0.5) / 2 - 0.5, i.e. taps 3/4 and 1/4 (9 3 3 1 / 16).
template <typename A, typename T> void upsampleFlow(RowPool& pool, const Plane<T>& in, Plane<T>& out, T max)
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
                dst[2 * i] = A::clampFlow(A::upFinish(3 * l[i] + l[i - 1]), max);
                dst[2 * i + 1] = A::clampFlow(A::upFinish(3 * l[i] + l[i + 1]), max);
            }
            for (int x = 2 * pairs; x < out.width; ++x) // odd fine width: the last column clamps
                dst[x] = A::clampFlow(A::upFinish(3 * l[cw - 1] + l[cw - 1]), max);
        }
    });
}

} // namespace detail

// The filter state and stages. Every buffer is allocated in the constructor
// (parameters already checked by checkFlowParams); a frame allocates nothing.
template <typename T, typename A> struct FlowPipeline {
    struct Level {
        int w = 0, h = 0;
        FlowLevelParams params;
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
    FlowParams params;
    std::vector<Level> levels;
    std::uint64_t frames = 0;
    detail::RowPool pool;

    FlowPipeline(int width_, int height_, FlowParams params_)
        : width(width_), height(height_), pool(params_.threads)
    {
        int w = width, h = height;
        for (const FlowLevelParams& lp : params_.levels) {
            Level L;
            L.w = w;
            L.h = h;
            L.params = lp;
            L.substeps = std::max(1, int(std::ceil(lp.maxflow)));
            L.maxflow = A::pixels(lp.maxflow);
            L.gamma = A::gamma(lp.gamma);
            for (Plane<T>* p : {&L.intensity, &L.a0, &L.ax, &L.ay, &L.a0Old, &L.flowU, &L.flowV, &L.du,
                                &L.dv, &L.baseU, &L.baseV, &L.tA, &L.tB})
                *p = Plane<T>(w, h);
            levels.push_back(std::move(L));
            w /= 2;
            h /= 2;
        }
        params = std::move(params_);
    }
    FlowPipeline(const FlowPipeline&) = delete;
    FlowPipeline& operator=(const FlowPipeline&) = delete;

    void imageModel(Level& L)
    {
        // A0 = Sx Sy I, Ax = Dx Sy I, Ay = Dy Sx I
        if constexpr (A::fusedPasses) {
            A::imageModel(pool, L.intensity, L.a0, L.ax, L.ay);
            return;
        }
        detail::horizontal<A>(pool, L.intensity, L.tA, detail::smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        detail::vertical<A>(pool, L.intensity, L.tB, detail::smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        detail::vertical<A>(pool, L.tA, L.a0, detail::smoothTaps, [](auto s) { return A::smoothSecond(T(s)); });
        detail::horizontal<A>(pool, L.tB, L.ax, detail::derivativeTaps, [](auto s) { return A::derivative(T(s)); });
        detail::vertical<A>(pool, L.tA, L.ay, detail::derivativeTaps, [](auto s) { return A::derivative(T(s)); });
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
                detail::upwindRow<A>(qu, qv, c, pu, pv, d, e, w - e, step);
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
            std::vector<T> residual(std::size_t(L.w)), rowU(std::size_t(L.w)), rowV(std::size_t(L.w));
            for (int y = y0; y < y1; ++y) {
                T* du = u.row(y);
                T* dv = v.row(y);
                T* pu = du;
                T* pv = dv;
                if (baseU) {
                    pu = rowU.data();
                    pv = rowV.data();
                    detail::addRow(baseU->row(y), du, pu, L.w);
                    detail::addRow(baseV->row(y), dv, pv, L.w);
                }
                const T* a0 = L.a0.row(y);
                T* r = residual.data();
                for (int x = 0; x < L.w; ++x)
                    r[x] = A::bilinear(L.a0Old, x, y, pu[x], pv[x]) - a0[x];
                detail::updateRow<A>(L.ax.row(y), L.ay.row(y), r, pu, pv, L.w, L.gamma, L.maxflow);
                if (baseU) {
                    detail::subtractRow(pu, baseU->row(y), du, L.w);
                    detail::subtractRow(pv, baseV->row(y), dv, L.w);
                }
            }
        });
    }

    void smooth(Level& L, Plane<T>& u, Plane<T>& v)
    {
        for (Plane<T>* p : {&u, &v})
            for (int i = 0; i < L.params.smoothIterations; ++i) {
                detail::horizontal<A>(pool, *p, L.tA, detail::boxTaps, [](auto s) { return A::box(T(s)); });
                detail::vertical<A>(pool, L.tA, *p, detail::boxTaps, [](auto s) { return A::box(T(s)); });
            }
    }

    // The update, then the smoothing of (u, v); on finer levels (a base) also
    // the level's total flow, base + delta clamped to +-maxflow.
    void updateAndSmooth(Level& L, Plane<T>& u, Plane<T>& v, const Plane<T>* baseU, const Plane<T>* baseV)
    {
        if constexpr (A::fusedPasses) {
            A::updateSmooth(pool, L.a0Old, L.a0, L.ax, L.ay, baseU, baseV, u, v, L.tA, L.tB,
                            L.params.smoothIterations, L.gamma, L.maxflow, baseU ? &L.flowU : nullptr,
                            baseU ? &L.flowV : nullptr);
            return;
        }
        update(L, u, v, baseU, baseV);
        smooth(L, u, v);
        if (!baseU)
            return;
        const std::size_t n = baseU->data.size();
        const T* __restrict bu = baseU->data.data();
        const T* __restrict bv = baseV->data.data();
        const T* __restrict du = u.data.data();
        const T* __restrict dv = v.data.data();
        T* __restrict fu = L.flowU.data.data();
        T* __restrict fv = L.flowV.data.data();
        const T max = L.maxflow;
        for (std::size_t i = 0; i < n; ++i) {
            fu[i] = A::clampFlow(bu[i] + du[i], max);
            fv[i] = A::clampFlow(bv[i] + dv[i], max);
        }
    }

    void runCoarsest(Level& L, bool newFrame)
    {
        if (newFrame)
            propagate(L, L.flowU, L.flowV, nullptr, nullptr);
        updateAndSmooth(L, L.flowU, L.flowV, nullptr, nullptr);
    }

    void runFiner(Level& L, const Level& coarse, bool newFrame)
    {
        detail::upsampleFlow<A>(pool, coarse.flowU, L.baseU, L.maxflow);
        detail::upsampleFlow<A>(pool, coarse.flowV, L.baseV, L.maxflow);
        if (newFrame && params.propagateDeltas)
            propagate(L, L.du, L.dv, &L.baseU, &L.baseV);
        updateAndSmooth(L, L.du, L.dv, &L.baseU, &L.baseV);
    }

    // Feeds the next frame; the stride and size are checked.
    std::expected<void, std::string> push(std::span<const std::uint8_t> grey, std::size_t stride)
    {
        if (stride < std::size_t(width) || grey.size() < stride * std::size_t(height - 1) + std::size_t(width))
            return std::unexpected("flow: frame of " + std::to_string(grey.size()) + " bytes with stride " +
                                   std::to_string(stride) + " cannot hold " + std::to_string(width) + "x" +
                                   std::to_string(height) + " grey pixels");
        auto& L0 = levels[0];
        for (int y = 0; y < height; ++y) {
            const std::uint8_t* src = grey.data() + std::size_t(y) * stride;
            T* dst = L0.intensity.row(y);
            for (int x = 0; x < width; ++x)
                dst[x] = A::fromU8(src[x]);
        }
        for (std::size_t l = 1; l < levels.size(); ++l)
            detail::downsample<A>(pool, levels[l - 1].intensity, levels[l].intensity);
        const std::size_t finest = std::size_t(params.finestLevel);
        for (std::size_t l = finest; l < levels.size(); ++l)
            imageModel(levels[l]);

        for (int it = 0; frames > 0 && it < params.iterations; ++it) {
            runCoarsest(levels.back(), it == 0);
            for (std::size_t l = levels.size() - 1; l-- > finest;)
                runFiner(levels[l], levels[l + 1], it == 0);
        }
        for (std::size_t l = finest; frames > 0 && l-- > 0;) { // below the finest level: up-sampled only
            auto& L = levels[l];
            detail::upsampleFlow<A>(pool, levels[l + 1].flowU, L.flowU, L.maxflow);
            detail::upsampleFlow<A>(pool, levels[l + 1].flowV, L.flowV, L.maxflow);
        }
        for (auto& L : levels)
            std::swap(L.a0Old, L.a0);
        ++frames;
        return {};
    }
};

} // namespace camhead::kernels
