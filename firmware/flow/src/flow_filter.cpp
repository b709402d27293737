// Flow-filter golden model: the float reference over the pipeline of camhead_flow_kernel
// (hal/kernels), and the fixed-point variant, which is that library's FixedFlowKernel.
#include "camhead/flow/flow_filter.hpp"

#include "camhead/kernels/flow_pipeline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace camhead::flow {

namespace {

using kernels::detail::RowPool;

// ---------------------------------------------------------------------------
// The float arithmetic policy of kernels::FlowPipeline (the fixed-point one is
// kernels::FixedFlowArith): how a sum of integer filter taps is normalised,
// how flow is stored and how the update divides.
struct FloatArith {
    // Its own fused row kernels for the image model, update and smoothing
    // (defined below); the generic separable passes are the IP's.
    static constexpr bool fusedPasses = true;
    static void imageModel(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax,
                           Plane<float>& ay);
    static void updateRows(const Plane<float>& old, const Plane<float>& a0, const Plane<float>& ax,
                           const Plane<float>& ay, const Plane<float>* baseU, const Plane<float>* baseV,
                           Plane<float>& u, Plane<float>& v, float gamma, float max, int y0, int y1);
    static void smooth(RowPool& pool, Plane<float>& u, Plane<float>& v, Plane<float>& tmpU, Plane<float>& tmpV,
                       int iterations);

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

// ---------------------------------------------------------------------------
// The float row kernels.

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
        FloatArith::update(gx[x], gy[x], r, gamma, max, nu, nv);
        u[x] = Delta ? nu - baseU[x] : nu;
        v[x] = Delta ? nv - baseV[x] : nv;
    }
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

void FloatArith::imageModel(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax,
                            Plane<float>& ay)
{
    imageModelFloat(pool, in, a0, ax, ay);
}

void FloatArith::updateRows(const Plane<float>& old, const Plane<float>& a0, const Plane<float>& ax,
                            const Plane<float>& ay, const Plane<float>* baseU, const Plane<float>* baseV,
                            Plane<float>& u, Plane<float>& v, float gamma, float max, int y0, int y1)
{
    GatherRows rows(old.width);
    for (int y = y0; y < y1; ++y)
        if (baseU)
            updateRowFloat<true>(old, y, a0.row(y), ax.row(y), ay.row(y), baseU->row(y), baseV->row(y), u.row(y),
                                 v.row(y), gamma, max, rows);
        else
            updateRowFloat<false>(old, y, a0.row(y), ax.row(y), ay.row(y), nullptr, nullptr, u.row(y), v.row(y),
                                  gamma, max, rows);
}

void FloatArith::smooth(RowPool& pool, Plane<float>& u, Plane<float>& v, Plane<float>& tmpU, Plane<float>& tmpV,
                        int iterations)
{
    for (int i = 0; i < iterations; ++i) {
        boxSmoothFloat(pool, u, v, tmpU, tmpV);
        std::swap(u.data, tmpU.data);
        std::swap(v.data, tmpV.data);
    }
}

} // namespace

// ---------------------------------------------------------------------------

Status validate(const Params& params, int width, int height)
{
    if (std::string why = kernels::checkFlowParams(params, width, height); !why.empty())
        return fail(Errc::invalid_argument, std::move(why));
    return ok();
}

// float: the reference pipeline, instantiated here; int32: the IP's datapath,
// compiled once in camhead_flow_kernel. Both give the same small interface.
template <> struct BasicFlowFilter<float>::State {
    kernels::FlowPipeline<float, FloatArith> impl;

    State(int width, int height, Params params) : impl(width, height, std::move(params)) {}
    std::expected<void, std::string> push(std::span<const std::uint8_t> grey, std::size_t stride)
    {
        return impl.push(grey, stride);
    }
    const Plane<float>& flowU() const { return impl.levels[0].flowU; }
    const Plane<float>& flowV() const { return impl.levels[0].flowV; }
    int width() const { return impl.width; }
    int height() const { return impl.height; }
    const Params& params() const { return impl.params; }
    std::uint64_t frames() const { return impl.frames; }
    static float toPixels(float q) { return FloatArith::toPixels(q); }
};

template <> struct BasicFlowFilter<std::int32_t>::State {
    kernels::FixedFlowKernel impl;

    explicit State(kernels::FixedFlowKernel kernel) : impl(std::move(kernel)) {}
    std::expected<void, std::string> push(std::span<const std::uint8_t> grey, std::size_t stride)
    {
        return impl.push(grey, stride);
    }
    const Plane<std::int32_t>& flowU() const { return impl.flowU(); }
    const Plane<std::int32_t>& flowV() const { return impl.flowV(); }
    int width() const { return impl.width(); }
    int height() const { return impl.height(); }
    const Params& params() const { return impl.params(); }
    std::uint64_t frames() const { return impl.frames(); }
    static float toPixels(std::int32_t q) { return kernels::FixedFlowArith::toPixels(q); }
};

template <typename T>
Result<BasicFlowFilter<T>> BasicFlowFilter<T>::create(int width, int height, Params params)
{
    if (auto s = validate(params, width, height); !s)
        return fail(s.error());
    if constexpr (std::is_floating_point_v<T>) {
        return BasicFlowFilter(std::make_unique<State>(width, height, std::move(params)));
    } else {
        auto kernel = kernels::FixedFlowKernel::create(width, height, std::move(params));
        if (!kernel)
            return fail(Errc::invalid_argument, std::move(kernel.error()));
        return BasicFlowFilter(std::make_unique<State>(std::move(*kernel)));
    }
}

template <typename T> BasicFlowFilter<T>::BasicFlowFilter(std::unique_ptr<State> state) : state_(std::move(state)) {}
template <typename T> BasicFlowFilter<T>::BasicFlowFilter(BasicFlowFilter&&) noexcept = default;
template <typename T> BasicFlowFilter<T>& BasicFlowFilter<T>::operator=(BasicFlowFilter&&) noexcept = default;
template <typename T> BasicFlowFilter<T>::~BasicFlowFilter() = default;

template <typename T> Status BasicFlowFilter<T>::push(std::span<const std::uint8_t> grey, std::size_t stride)
{
    if (auto pushed = state_->push(grey, stride); !pushed)
        return fail(Errc::invalid_argument, std::move(pushed.error()));
    return ok();
}

template <typename T> FlowField BasicFlowFilter<T>::flow() const
{
    const Plane<T>& u = state_->flowU();
    const Plane<T>& v = state_->flowV();
    FlowField f{Plane<float>(u.width, u.height), Plane<float>(u.width, u.height)};
    for (std::size_t i = 0; i < f.u.data.size(); ++i) {
        f.u.data[i] = State::toPixels(u.data[i]);
        f.v.data[i] = State::toPixels(v.data[i]);
    }
    return f;
}

template <typename T> const Plane<T>& BasicFlowFilter<T>::flowU() const { return state_->flowU(); }
template <typename T> const Plane<T>& BasicFlowFilter<T>::flowV() const { return state_->flowV(); }
template <typename T> int BasicFlowFilter<T>::width() const { return state_->width(); }
template <typename T> int BasicFlowFilter<T>::height() const { return state_->height(); }
template <typename T> const Params& BasicFlowFilter<T>::params() const { return state_->params(); }
template <typename T> std::uint64_t BasicFlowFilter<T>::frames() const { return state_->frames(); }

template class BasicFlowFilter<float>;
template class BasicFlowFilter<std::int32_t>;

std::vector<float> warpBackward(std::span<const float> image, int width, int height, const FlowField& flow)
{
    Plane<float> in(width, height);
    std::copy(image.begin(), image.begin() + std::ptrdiff_t(in.data.size()), in.data.begin());
    std::vector<float> out(in.data.size());
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            out[std::size_t(y) * width + x] = FloatArith::bilinear(in, x, y, flow.u.at(x, y), flow.v.at(x, y));
    return out;
}

} // namespace camhead::flow
