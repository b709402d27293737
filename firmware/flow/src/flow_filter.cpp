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
    // Its own fused row kernels for the image model and for update + smoothing
    // (+ the total flow on finer levels), defined below; the generic separable
    // passes are the IP's.
    static constexpr bool fusedPasses = true;
    static void imageModel(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax,
                           Plane<float>& ay);
    static void updateSmooth(RowPool& pool, const Plane<float>& old, const Plane<float>& a0, const Plane<float>& ax,
                             const Plane<float>& ay, const Plane<float>* baseU, const Plane<float>* baseV,
                             Plane<float>& u, Plane<float>& v, Plane<float>& tmpU, Plane<float>& tmpV,
                             int iterations, float gamma, float max, Plane<float>* flowU, Plane<float>* flowV);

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
// The float row kernels. With GCC on x86-64 each also has an AVX2 clone,
// chosen once at load time (function multiversioning, target_clones): the same
// element-wise operations eight lanes wide instead of SSE2's four and no FMA
// (avx2 does not enable it), so both clones give the same bits. Elsewhere
// (aarch64: NEON; Clang) the portable loops only.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define CAMHEAD_FLOW_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CAMHEAD_FLOW_CLONES
#endif

// Scratch of the float update, one row long, structure of arrays so every
// sweep but the gather vectorises. Grown on demand and kept per thread (the
// calling thread and the RowPool's workers), so after the first frame a
// frame allocates nothing (and touches no fresh pages).
struct GatherRows {
    void reserve(int w)
    {
        for (std::vector<int>* r : {&offset, &inside})
            if (r->size() < std::size_t(w))
                r->resize(std::size_t(w));
        for (std::vector<float>* r : {&fx, &fy, &pu, &pv, &q00, &q01, &q10, &q11})
            if (r->size() < std::size_t(w))
                r->resize(std::size_t(w));
    }
    std::vector<int> offset, inside;
    std::vector<float> fx, fy, pu, pv, q00, q01, q10, q11;
};

struct RowScratch {
    GatherRows gather;
    std::vector<float> line, line2, ring;
    // the rows of `n` box stages' rings (and two padded lines) for width w
    void reserve(int w, std::size_t ringFloats)
    {
        gather.reserve(w);
        for (std::vector<float>* r : {&line, &line2})
            if (r->size() < std::size_t(w) + 4)
                r->resize(std::size_t(w) + 4);
        if (ring.size() < ringFloats)
            ring.resize(ringFloats);
    }
};

RowScratch& rowScratch()
{
    thread_local RowScratch scratch;
    return scratch;
}

// The float update of one row in three sweeps: (1, vectorised) the prior
// (base + delta on finer levels), the fetch position's integer offset into
// A0_old, its bilinear fractions and whether its 2x2 neighbourhood is inside;
// (2, scalar) the gather of the four neighbours into four rows (edges clamp);
// (3, vectorised) the blend, the closed form and the posterior delta (or flow)
// written to (u, v). (uIn, vIn) is the delta (or flow) before the update;
// without Delta it is the flow itself and the base is not read.
template <bool Delta>
CAMHEAD_FLOW_CLONES void updateRowFloat(const float* __restrict old, int w, int h, int y, const float* __restrict a0,
                                        const float* __restrict gx, const float* __restrict gy,
                                        const float* __restrict baseU, const float* __restrict baseV,
                                        const float* __restrict uIn, const float* __restrict vIn,
                                        float* __restrict u, float* __restrict v, float gamma, float max,
                                        GatherRows& g)
{
    int* __restrict offset = g.offset.data();
    int* __restrict inside = g.inside.data();
    float* __restrict fx = g.fx.data();
    float* __restrict fy = g.fy.data();
    float* __restrict pu = g.pu.data();
    float* __restrict pv = g.pv.data();
    float* __restrict q00 = g.q00.data();
    float* __restrict q01 = g.q01.data();
    float* __restrict q10 = g.q10.data();
    float* __restrict q11 = g.q11.data();
    const float fy0 = float(y);
    for (int x = 0; x < w; ++x) { // apart from the loop below: together they do not vectorise in the clones
        pu[x] = Delta ? baseU[x] + uIn[x] : uIn[x];
        pv[x] = Delta ? baseV[x] + vIn[x] : vIn[x];
    }
    for (int x = 0; x < w; ++x) {
        const float sx = float(x) - pu[x], sy = fy0 - pv[x];
        const int ix = int(sx + 256.0f) - 256, iy = int(sy + 256.0f) - 256; // floor: |flow| < 256
        fx[x] = sx - float(ix);
        fy[x] = sy - float(iy);
        offset[x] = iy * w + ix;
        inside[x] = (ix >= 0) & (iy >= 0) & (ix < w - 1) & (iy < h - 1);
    }
    for (int x = 0; x < w; ++x) {
        if (inside[x]) [[likely]] {
            const float* p = old + offset[x];
            q00[x] = p[0];
            q01[x] = p[1];
            q10[x] = p[w];
            q11[x] = p[w + 1];
        } else {
            // the same fetch position as sweep 1, recomputed on this rare path
            const float sx = float(x) - pu[x], sy = fy0 - pv[x];
            const int ix = int(sx + 256.0f) - 256, iy = int(sy + 256.0f) - 256;
            const int x0 = std::clamp(ix, 0, w - 1), x1 = std::clamp(ix + 1, 0, w - 1);
            const int y0 = std::clamp(iy, 0, h - 1), y1 = std::clamp(iy + 1, 0, h - 1);
            q00[x] = old[std::size_t(y0) * w + x0];
            q01[x] = old[std::size_t(y0) * w + x1];
            q10[x] = old[std::size_t(y1) * w + x0];
            q11[x] = old[std::size_t(y1) * w + x1];
        }
    }
    for (int x = 0; x < w; ++x) {
        const float top = q00[x] + fx[x] * (q01[x] - q00[x]), bottom = q10[x] + fx[x] * (q11[x] - q10[x]);
        const float r = top + fy[x] * (bottom - top) - a0[x];
        float nu = pu[x], nv = pv[x];
        FloatArith::update(gx[x], gy[x], r, gamma, max, nu, nv);
        u[x] = Delta ? nu - baseU[x] : nu;
        v[x] = Delta ? nv - baseV[x] : nv;
    }
}

// One output row of the separable 5x5 box filter: the vertical sum of five
// rows (the caller clamps them to the edges) into a padded line, then the
// horizontal sum along it (edges clamp).
CAMHEAD_FLOW_CLONES void boxRow(const float* __restrict r0, const float* __restrict r1, const float* __restrict r2,
            const float* __restrict r3, const float* __restrict r4, float* line, float* __restrict dst, int w)
{
    float* __restrict l = line + 2;
    for (int x = 0; x < w; ++x)
        l[x] = r0[x] + r1[x] + r2[x] + r3[x] + r4[x];
    l[-2] = l[-1] = l[0];
    l[w] = l[w + 1] = l[w - 1];
    const float* b = line; // the line l wrote: not restrict
    for (int x = 0; x < w; ++x)
        dst[x] = (b[x] + b[x + 1] + b[x + 2] + b[x + 3] + b[x + 4]) * (1.0f / 25.0f);
}

// The total flow of a finer level's row: base + delta, clamped to +-max.
CAMHEAD_FLOW_CLONES void totalFlowRow(const float* __restrict bu, const float* __restrict bv, const float* __restrict du,
                  const float* __restrict dv, float* __restrict fu, float* __restrict fv, float max, int w)
{
    for (int x = 0; x < w; ++x) {
        fu[x] = FloatArith::clampFlow(bu[x] + du[x], max);
        fv[x] = FloatArith::clampFlow(bv[x] + dv[x], max);
    }
}

// The update of a level and `n` passes of the 5x5 box filter over both flow
// components, streamed row by row: stage 0 updates row y, stage k (box pass k)
// makes its row y as soon as stage k-1 has made row y + 2, so the stages in
// between live in rings of eight rows (five are read) and only the last one
// writes planes: the smoothed (u, v) into (outU, outV), and on finer levels the
// total flow clamp(base + delta). Each thread's slice of output rows makes
// the rows of the earlier stages it reads itself (2 more rows each side per
// later stage), so every row is computed the same way whatever the slicing,
// and the same as the update and n box passes over whole planes. (u, v) are
// only read (the update's prior), so no slice writes what another reads.
void updateSmoothFloat(RowPool& pool, const Plane<float>& old, const Plane<float>& a0, const Plane<float>& ax,
                       const Plane<float>& ay, const Plane<float>* baseU, const Plane<float>* baseV,
                       const Plane<float>& u, const Plane<float>& v, Plane<float>& outU, Plane<float>& outV, int n,
                       float gamma, float max, Plane<float>* flowU, Plane<float>* flowV)
{
    const int w = u.width, h = u.height;
    constexpr int kRing = 8;
    pool.run(h, [&](int y0, int y1) {
        RowScratch& rs = rowScratch();
        rs.reserve(w, std::size_t(n) * 2 * kRing * std::size_t(w));
        GatherRows& scratch = rs.gather;
        std::vector<float>& line = rs.line;
        std::vector<float>& ring = rs.ring;
        std::vector<int> next(std::size_t(n) + 1), end(std::size_t(n) + 1);
        for (int k = 0; k <= n; ++k) {
            next[std::size_t(k)] = std::max(0, y0 - 2 * (n - k));
            end[std::size_t(k)] = std::min(h, y1 + 2 * (n - k));
        }
        auto ringRow = [&](int k, int c, int y) {
            return ring.data() + ((std::size_t(k) * 2 + std::size_t(c)) * kRing + std::size_t(y % kRing)) * w;
        };
        auto target = [&](int k, int c, int y) { return k == n ? (c ? outV : outU).row(y) : ringRow(k, c, y); };
        for (bool progress = true; progress;) {
            progress = false;
            for (int k = 0; k <= n; ++k) {
                const int y = next[std::size_t(k)];
                if (y >= end[std::size_t(k)] || (k > 0 && next[std::size_t(k - 1)] <= std::min(y + 2, h - 1)))
                    continue;
                float* du = target(k, 0, y);
                float* dv = target(k, 1, y);
                if (k == 0) {
                    if (baseU)
                        updateRowFloat<true>(old.data.data(), w, h, y, a0.row(y), ax.row(y), ay.row(y), baseU->row(y),
                                             baseV->row(y), u.row(y), v.row(y), du, dv, gamma, max, scratch);
                    else
                        updateRowFloat<false>(old.data.data(), w, h, y, a0.row(y), ax.row(y), ay.row(y), nullptr,
                                              nullptr, u.row(y), v.row(y), du, dv, gamma, max, scratch);
                } else {
                    const int rows[5] = {std::max(y - 2, 0), std::max(y - 1, 0), y, std::min(y + 1, h - 1),
                                         std::min(y + 2, h - 1)};
                    for (int c = 0; c < 2; ++c)
                        boxRow(ringRow(k - 1, c, rows[0]), ringRow(k - 1, c, rows[1]), ringRow(k - 1, c, rows[2]),
                               ringRow(k - 1, c, rows[3]), ringRow(k - 1, c, rows[4]), line.data(),
                               c ? dv : du, w);
                }
                if (k == n && flowU)
                    totalFlowRow(baseU->row(y), baseV->row(y), du, dv, flowU->row(y), flowV->row(y), max, w);
                next[std::size_t(k)] = y + 1;
                progress = true;
            }
        }
    });
}

// One row of the float image model: the vertical smoothing and derivative of
// five input rows (the caller clamps them) into two padded lines, then the
// horizontal filters along them: A0 = Sx(Sy I), Ax = Dx(Sy I), Ay = Sx(Dy I).
CAMHEAD_FLOW_CLONES void imageModelRow(const float* __restrict r0, const float* __restrict r1, const float* __restrict r2,
                   const float* __restrict r3, const float* __restrict r4, float* smoothLine, float* derivLine,
                   float* __restrict o0, float* __restrict ox, float* __restrict oy, int w)
{
    float* __restrict sl = smoothLine + 2;
    float* __restrict dl = derivLine + 2;
    for (int x = 0; x < w; ++x) {
        sl[x] = (r0[x] + r4[x]) + 4.0f * (r1[x] + r3[x]) + 6.0f * r2[x];
        dl[x] = (r4[x] - r0[x]) + 2.0f * (r3[x] - r1[x]);
    }
    sl[-2] = sl[-1] = sl[0];
    sl[w] = sl[w + 1] = sl[w - 1];
    dl[-2] = dl[-1] = dl[0];
    dl[w] = dl[w + 1] = dl[w - 1];
    const float* s = smoothLine;
    const float* d = derivLine;
    for (int x = 0; x < w; ++x) {
        o0[x] = ((s[x] + s[x + 4]) + 4.0f * (s[x + 1] + s[x + 3]) + 6.0f * s[x + 2]) * (1.0f / 256.0f);
        ox[x] = ((s[x + 4] - s[x]) + 2.0f * (s[x + 3] - s[x + 1])) * (1.0f / 128.0f);
        oy[x] = ((d[x] + d[x + 4]) + 4.0f * (d[x + 1] + d[x + 3]) + 6.0f * d[x + 2]) * (1.0f / 128.0f);
    }
}

void imageModelFloat(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax, Plane<float>& ay)
{
    const int w = in.width, h = in.height;
    pool.run(h, [&](int y0, int y1) {
        RowScratch& rs = rowScratch();
        rs.reserve(w, 0);
        std::vector<float>& smoothLine = rs.line;
        std::vector<float>& derivLine = rs.line2;
        for (int y = y0; y < y1; ++y)
            imageModelRow(in.row(std::max(y - 2, 0)), in.row(std::max(y - 1, 0)), in.row(y),
                          in.row(std::min(y + 1, h - 1)), in.row(std::min(y + 2, h - 1)), smoothLine.data(),
                          derivLine.data(), a0.row(y), ax.row(y), ay.row(y), w);
    });
}

void FloatArith::imageModel(RowPool& pool, const Plane<float>& in, Plane<float>& a0, Plane<float>& ax,
                            Plane<float>& ay)
{
    imageModelFloat(pool, in, a0, ax, ay);
}

void FloatArith::updateSmooth(RowPool& pool, const Plane<float>& old, const Plane<float>& a0, const Plane<float>& ax,
                              const Plane<float>& ay, const Plane<float>* baseU, const Plane<float>* baseV,
                              Plane<float>& u, Plane<float>& v, Plane<float>& tmpU, Plane<float>& tmpV,
                              int iterations, float gamma, float max, Plane<float>* flowU, Plane<float>* flowV)
{
    updateSmoothFloat(pool, old, a0, ax, ay, baseU, baseV, u, v, tmpU, tmpV, iterations, gamma, max, flowU, flowV);
    std::swap(u.data, tmpU.data);
    std::swap(v.data, tmpV.data);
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
