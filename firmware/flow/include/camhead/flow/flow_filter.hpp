// Flow-filter (Adarve & Mahony): dense optical flow as a pyramid of filter loops, streaming.
#pragma once

#include "camhead/hal/result.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

namespace camhead::flow {

// A row-major single-channel plane without padding.
template <typename T> struct Plane {
    int width = 0;
    int height = 0;
    std::vector<T> data;

    Plane() = default;
    Plane(int w, int h, T fill = T{}) : width(w), height(h), data(std::size_t(w) * h, fill) {}
    T* row(int y) { return data.data() + std::size_t(y) * width; }
    const T* row(int y) const { return data.data() + std::size_t(y) * width; }
    T& at(int x, int y) { return data[std::size_t(y) * width + x]; }
    T at(int x, int y) const { return data[std::size_t(y) * width + x]; }
};

// Optical flow in pixels per frame at the input resolution: a point at x in
// the previous frame is at x + (u, v) in the new one.
struct FlowField {
    Plane<float> u;
    Plane<float> v;
};

// Parameters of one pyramid level.
struct LevelParams {
    // Temporal regularisation weight, in units of (intensity in [0, 1])^2.
    // Table 2.10 quotes gamma for 8-bit intensities: divide those by 255^2.
    float gamma = 0.004f;
    // Passes of the separable 5-tap box filter applied to the updated flow.
    int smoothIterations = 2;
    // Largest flow at this level's resolution in pixels per frame: the flow is
    // clamped to +-maxflow and propagation takes ceil(maxflow) sub-steps (CFL).
    float maxflow = 2.0f;
};

struct Params {
    // levels[0] is the input resolution, every further level halves it;
    // levels.back() is the coarsest, which runs the full filter.
    std::vector<LevelParams> levels;
    // Pixels at each image edge that propagation leaves unchanged.
    int border = 3;
    // Update passes per frame over the whole pyramid (the flow-filter does 1;
    // more refine the flow of a single frame pair). Propagation runs once.
    int iterations = 1;
    // Transport each finer level's delta flow by the up-sampled coarser flow
    // before its update, like the coarsest level's flow (ceil(maxflow) upwind
    // sub-steps at that level). Off keeps the delta in place between frames:
    // cheaper, and the delta is small and smooth (the default).
    bool propagateDeltas = false;
    // The finest level that runs the update (0: the input resolution). The
    // levels below it only up-sample the flow of the level above (x2,
    // bilinear), like OpenCV DIS's finest_scale: each skipped level saves
    // about three quarters of the work, the flow is smoother.
    int finestLevel = 0;
    // Rows are split over this many threads (1: the calling thread only).
    int threads = 1;

    // `levels` levels for flows up to `maxflow` input pixels per frame:
    // maxflow halves per level, gamma and smoothing as Table 2.10 (gamma
    // 250 at the coarsest and 100 below it on the 8-bit scale, smoothing 2
    // at the coarsest and 3 below).
    static Params forMaxflow(float maxflow, int levels);
};

// Checks parameters against an input geometry; the error names the field.
Status validate(const Params& params, int width, int height);

// The filter over a stream of 8-bit grey frames, one push() per frame; state
// (image models and flow of every level) is kept between frames.
//
// T = float is the reference. T = std::int32_t is the fixed-point datapath of
// the flow IP (fpga-bitstreams/panohead/ip/flow.json):
//   intensity pyramid  Q12   (1.0 = 4096, from 8-bit codes as round(c * 4096 / 255))
//   A0, Ax, Ay         Q16   (intensity, and intensity per pixel)
//   flow and delta     Q10   (1/1024 pixel), clamped to +-maxflow
//   gamma              Q32   (it is compared with |g|^2, which is Q32)
//   bilinear weights   8-bit fractions; every normalising shift rounds half up.
template <typename T> class BasicFlowFilter {
public:
    static Result<BasicFlowFilter> create(int width, int height, Params params);

    BasicFlowFilter(BasicFlowFilter&&) noexcept;
    BasicFlowFilter& operator=(BasicFlowFilter&&) noexcept;
    ~BasicFlowFilter();

    // Feeds the next frame (width x height 8-bit grey, `stride` bytes per row).
    // The first frame only initialises the image models; flow stays zero.
    Status push(std::span<const std::uint8_t> grey, std::size_t stride);

    // Flow of the last frame at the input resolution, in pixels per frame.
    FlowField flow() const;
    // The same in the native format (float pixels, or Q10 for the fixed variant).
    const Plane<T>& flowU() const;
    const Plane<T>& flowV() const;

    int width() const;
    int height() const;
    const Params& params() const;
    std::uint64_t frames() const;

    // Fractional bits of the native flow format (0 for float).
    static constexpr int flowFractionBits = std::is_floating_point_v<T> ? 0 : 10;

private:
    struct State;
    explicit BasicFlowFilter(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

using FlowFilter = BasicFlowFilter<float>;
using FixedFlowFilter = BasicFlowFilter<std::int32_t>;

// Bilinear backward warp of a float image by a flow: out(x) = in(x - w(x)),
// the prediction of the next frame from the previous one. Edges clamp.
std::vector<float> warpBackward(std::span<const float> image, int width, int height,
                                const FlowField& flow);

} // namespace camhead::flow
