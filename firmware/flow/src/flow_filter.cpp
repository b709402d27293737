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
    // q - dt * vel * diff
    struct Step {
        float dt;
        explicit Step(int n) : dt(1.0f / float(n)) {}
        float operator()(float q, float vel, float diff) const { return q - dt * vel * diff; }
    };
    // correction along g of the residual r: g * r / (gamma + |g|^2)
    static void update(float gx, float gy, float r, float gamma, float max, float& u, float& v)
    {
        const float k = r / (gamma + gx * gx + gy * gy);
        float nu = u + gx * k, nv = v + gy * k;
        if (!std::isfinite(nu) || !std::isfinite(nv))
            nu = nv = 0.0f;
        u = std::clamp(nu, -max, max);
        v = std::clamp(nv, -max, max);
    }
    static float clampFlow(float q, float max) { return std::clamp(q, -max, max); }
    static float bilinear(const Plane<float>& p, int x, int y, float dx, float dy)
    {
        const float sx = float(x) - dx, sy = float(y) - dy;
        const float fx0 = std::floor(sx), fy0 = std::floor(sy);
        const float fx = sx - fx0, fy = sy - fy0;
        const int x0 = std::clamp(int(fx0), 0, p.width - 1), x1 = std::clamp(int(fx0) + 1, 0, p.width - 1);
        const int y0 = std::clamp(int(fy0), 0, p.height - 1), y1 = std::clamp(int(fy0) + 1, 0, p.height - 1);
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
    struct Step {
        std::int64_t recip; // round(2^16 / n)
        explicit Step(int n) : recip((65536 + n / 2) / n) {}
        std::int32_t operator()(std::int32_t q, std::int32_t vel, std::int32_t diff) const
        {
            const std::int64_t p = std::int64_t(vel) * diff * recip; // Q10 * Q10 * Q16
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
    static std::int32_t clampFlow(std::int32_t q, std::int32_t max) { return std::clamp(q, -max, max); }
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

constexpr std::array<int, 5> smoothTaps{1, 4, 6, 4, 1};
constexpr std::array<int, 5> derivativeTaps{-1, -2, 0, 2, 1};
constexpr std::array<int, 5> boxTaps{1, 1, 1, 1, 1};

// [1/4 1/2 1/4] blur and decimation by two in both directions.
template <typename T> Plane<T> downsample(const Plane<T>& in, int w, int h)
{
    Plane<T> out(w, h);
    auto px = [&](int x, int y) { return in.at(std::clamp(x, 0, in.width - 1), std::clamp(y, 0, in.height - 1)); };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int sx = 2 * x, sy = 2 * y;
            auto rowSum = [&](int yy) {
                return Arith<T>::down(px(sx - 1, yy) + 2 * px(sx, yy) + px(sx + 1, yy));
            };
            out.at(x, y) = Arith<T>::down(rowSum(sy - 1) + 2 * rowSum(sy) + rowSum(sy + 1));
        }
    return out;
}

// Bilinear x2 up-sampling of a flow component, values doubled: fine pixel x
// sits at coarse (x + 0.5) / 2 - 0.5, i.e. taps 3/4 and 1/4.
template <typename T> Plane<T> upsampleFlow(const Plane<T>& in, int w, int h)
{
    Plane<T> out(w, h);
    auto idx = [](int i, int n) { return std::clamp(i, 0, n - 1); };
    for (int y = 0; y < h; ++y) {
        const int cy = idx(y / 2, in.height), ny = idx(y % 2 ? y / 2 + 1 : y / 2 - 1, in.height);
        const T* r0 = in.row(cy);
        const T* r1 = in.row(ny);
        T* dst = out.row(y);
        for (int x = 0; x < w; ++x) {
            const int cx = idx(x / 2, in.width), nx = idx(x % 2 ? x / 2 + 1 : x / 2 - 1, in.width);
            const T s = 9 * r0[cx] + 3 * r0[nx] + 3 * r1[cx] + r1[nx];
            dst[x] = Arith<T>::upFinish(s);
        }
    }
    return out;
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

    struct Level {
        int w = 0, h = 0;
        LevelParams params;
        int substeps = 1;
        T maxflow{};
        decltype(A::gamma(1.0f)) gamma{};
        Plane<T> intensity;
        Plane<T> a0, ax, ay, a0Old;
        Plane<T> u, v;       // coarsest: flow; finer: delta against the coarser level
        Plane<T> flowU, flowV; // total flow at this level
    };

    int width = 0, height = 0;
    Params params;
    std::vector<Level> levels;
    std::uint64_t frames = 0;
    RowPool pool;
    Plane<T> tmpA, tmpB, tmpC, tmpD; // scratch for separable passes

    explicit State(int threads) : pool(threads) {}

    void imageModel(Level& L)
    {
        // A0 = Sx Sy I, Ax = Dx Sy I, Ay = Dy Sx I
        horizontal(pool, L.intensity, tmpA, smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        vertical(pool, L.intensity, tmpB, smoothTaps, [](auto s) { return A::smoothFirst(T(s)); });
        vertical(pool, tmpA, L.a0, smoothTaps, [](auto s) { return A::smoothSecond(T(s)); });
        horizontal(pool, tmpB, L.ax, derivativeTaps, [](auto s) { return A::derivative(T(s)); });
        vertical(pool, tmpA, L.ay, derivativeTaps, [](auto s) { return A::derivative(T(s)); });
    }

    // Upwind transport of (pu, pv) by velocity (vu, vv) over one frame in
    // `substeps` steps of dt = 1/substeps, X then Y pass per step. With
    // velocity == payload this is the flow's own transport (Burgers).
    void propagate(Plane<T>& pu, Plane<T>& pv, const Plane<T>* vu, const Plane<T>* vv, int substeps)
    {
        const bool self = vu == nullptr;
        const int w = pu.width, h = pu.height, b = params.border;
        const typename A::Step step(substeps);
        for (int s = 0; s < substeps; ++s) {
            // X pass
            tmpA = pu;
            tmpB = pv;
            pool.run(h, [&](int y0, int y1) {
                for (int y = std::max(y0, b); y < std::min(y1, h - b); ++y) {
                    const T* qu = pu.row(y);
                    const T* qv = pv.row(y);
                    const T* vel = self ? qu : vu->row(y);
                    T* ou = tmpA.row(y);
                    T* ov = tmpB.row(y);
                    for (int x = std::max(b, 1); x < w - std::max(b, 1); ++x) {
                        const T c = vel[x];
                        const bool pos = c > T(0);
                        const T du = pos ? qu[x] - qu[x - 1] : qu[x + 1] - qu[x];
                        const T dv = pos ? qv[x] - qv[x - 1] : qv[x + 1] - qv[x];
                        ou[x] = step(qu[x], c, du);
                        ov[x] = step(qv[x], c, dv);
                    }
                }
            });
            // Y pass (velocity: the X-transported flow when self-transported)
            pu = tmpA;
            pv = tmpB;
            pool.run(h, [&](int y0, int y1) {
                for (int y = std::max({y0, b, 1}); y < std::min(y1, h - std::max(b, 1)); ++y) {
                    const T* qu0 = tmpA.row(y - 1);
                    const T* qu = tmpA.row(y);
                    const T* qu1 = tmpA.row(y + 1);
                    const T* qv0 = tmpB.row(y - 1);
                    const T* qv = tmpB.row(y);
                    const T* qv1 = tmpB.row(y + 1);
                    const T* vel = self ? qv : vv->row(y);
                    T* ou = pu.row(y);
                    T* ov = pv.row(y);
                    for (int x = b; x < w - b; ++x) {
                        const T c = vel[x];
                        const bool pos = c > T(0);
                        const T du = pos ? qu[x] - qu0[x] : qu1[x] - qu[x];
                        const T dv = pos ? qv[x] - qv0[x] : qv1[x] - qv[x];
                        ou[x] = step(qu[x], c, du);
                        ov[x] = step(qv[x], c, dv);
                    }
                }
            });
        }
    }

    // Prior (u, v) in, posterior out: w = w_p + g r / (gamma + |g|^2) with the
    // residual r = A0_old(x - w_p) - A0_new(x), the exact form of
    // Y_t - g.w_p of the closed-form 2x2 solve.
    void update(Level& L, Plane<T>& u, Plane<T>& v)
    {
        pool.run(L.h, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y) {
                T* pu = u.row(y);
                T* pv = v.row(y);
                const T* gx = L.ax.row(y);
                const T* gy = L.ay.row(y);
                const T* a0 = L.a0.row(y);
                for (int x = 0; x < L.w; ++x) {
                    const T r = A::bilinear(L.a0Old, x, y, pu[x], pv[x]) - a0[x];
                    A::update(gx[x], gy[x], r, L.gamma, L.maxflow, pu[x], pv[x]);
                }
            }
        });
    }

    void smooth(Plane<T>& p, int iterations)
    {
        for (int i = 0; i < iterations; ++i) {
            horizontal(pool, p, tmpC, boxTaps, [](auto s) { return A::box(T(s)); });
            vertical(pool, tmpC, p, boxTaps, [](auto s) { return A::box(T(s)); });
        }
    }

    void clampPlane(Plane<T>& p, T max)
    {
        for (T& q : p.data)
            q = A::clampFlow(q, max);
    }

    void runCoarsest(Level& L, bool newFrame)
    {
        if (newFrame)
            propagate(L.u, L.v, nullptr, nullptr, L.substeps);
        update(L, L.u, L.v);
        smooth(L.u, L.params.smoothIterations);
        smooth(L.v, L.params.smoothIterations);
        L.flowU = L.u;
        L.flowV = L.v;
    }

    void runFiner(Level& L, const Level& coarse, bool newFrame)
    {
        Plane<T> baseU = upsampleFlow(coarse.flowU, L.w, L.h);
        Plane<T> baseV = upsampleFlow(coarse.flowV, L.w, L.h);
        clampPlane(baseU, L.maxflow);
        clampPlane(baseV, L.maxflow);
        if (newFrame)
            propagate(L.u, L.v, &baseU, &baseV, L.substeps);
        Plane<T> wu = baseU, wv = baseV;
        for (std::size_t i = 0; i < wu.data.size(); ++i) {
            wu.data[i] += L.u.data[i];
            wv.data[i] += L.v.data[i];
        }
        update(L, wu, wv);
        for (std::size_t i = 0; i < wu.data.size(); ++i) {
            L.u.data[i] = wu.data[i] - baseU.data[i];
            L.v.data[i] = wv.data[i] - baseV.data[i];
        }
        smooth(L.u, L.params.smoothIterations);
        smooth(L.v, L.params.smoothIterations);
        L.flowU = baseU;
        L.flowV = baseV;
        for (std::size_t i = 0; i < wu.data.size(); ++i) {
            L.flowU.data[i] = A::clampFlow(L.flowU.data[i] + L.u.data[i], L.maxflow);
            L.flowV.data[i] = A::clampFlow(L.flowV.data[i] + L.v.data[i], L.maxflow);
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
        L.u = L.v = L.flowU = L.flowV = Plane<T>(w, h);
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
    L0.intensity = Plane<T>(s.width, s.height);
    for (int y = 0; y < s.height; ++y) {
        const std::uint8_t* src = grey.data() + std::size_t(y) * stride;
        T* dst = L0.intensity.row(y);
        for (int x = 0; x < s.width; ++x)
            dst[x] = Arith<T>::fromU8(src[x]);
    }
    for (std::size_t l = 1; l < s.levels.size(); ++l)
        s.levels[l].intensity = downsample(s.levels[l - 1].intensity, s.levels[l].w, s.levels[l].h);
    for (auto& L : s.levels)
        s.imageModel(L);

    for (int it = 0; s.frames > 0 && it < s.params.iterations; ++it) {
        s.runCoarsest(s.levels.back(), it == 0);
        for (std::size_t l = s.levels.size() - 1; l-- > 0;)
            s.runFiner(s.levels[l], s.levels[l + 1], it == 0);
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
