// The flow IP's fixed-point datapath (flow-filter of Adarve & Mahony), shared by
// the golden model (firmware/flow, camhead::flow::FixedFlowFilter) and the flow
// IP model (hal/emu FlowModel). A leaf: the C++ standard library only.
#pragma once

#include <cstdint>
#include <expected>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace camhead::kernels {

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

// Parameters of one pyramid level.
struct FlowLevelParams {
    // Temporal regularisation weight, in units of (intensity in [0, 1])^2.
    // Table 2.10 quotes gamma for 8-bit intensities: divide those by 255^2.
    float gamma = 0.004f;
    // Passes of the separable 5-tap box filter applied to the updated flow.
    int smoothIterations = 2;
    // Largest flow at this level's resolution in pixels per frame: the flow is
    // clamped to +-maxflow and propagation takes ceil(maxflow) sub-steps (CFL).
    float maxflow = 2.0f;
};

struct FlowParams {
    // levels[0] is the input resolution, every further level halves it;
    // levels.back() is the coarsest, which runs the full filter.
    std::vector<FlowLevelParams> levels;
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
    static FlowParams forMaxflow(float maxflow, int levels);
};

// Checks parameters against an input geometry: empty when they fit, else the
// reason, naming the field ("flow: ...").
std::string checkFlowParams(const FlowParams& params, int width, int height);

// The fixed-point filter over a stream of 8-bit grey frames, one push() per
// frame; state (image models and flow of every level) is kept between frames.
// The datapath of the flow IP (fpga-bitstreams/panohead/ip/flow.json):
//   intensity pyramid  Q12   (1.0 = 4096, from 8-bit codes as round(c * 4096 / 255))
//   A0, Ax, Ay         Q16   (intensity, and intensity per pixel)
//   flow and delta     Q10   (1/1024 pixel), clamped to +-maxflow
//   gamma              Q32   (it is compared with |g|^2, which is Q32)
//   bilinear weights   8-bit fractions; every normalising shift rounds half up.
class FixedFlowKernel {
public:
    // Fails with checkFlowParams' reason.
    static std::expected<FixedFlowKernel, std::string> create(int width, int height, FlowParams params);

    FixedFlowKernel(FixedFlowKernel&&) noexcept;
    FixedFlowKernel& operator=(FixedFlowKernel&&) noexcept;
    ~FixedFlowKernel();

    // Feeds the next frame (width x height 8-bit grey, `stride` bytes per row).
    // The first frame only initialises the image models; flow stays zero.
    std::expected<void, std::string> push(std::span<const std::uint8_t> grey, std::size_t stride);

    // Flow of the last frame at the input resolution, Q10 pixels per frame.
    const Plane<std::int32_t>& flowU() const;
    const Plane<std::int32_t>& flowV() const;

    int width() const;
    int height() const;
    const FlowParams& params() const;
    std::uint64_t frames() const;

    // Fractional bits of the flow format.
    static constexpr int flowFractionBits = 10;

private:
    struct State;
    explicit FixedFlowKernel(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

} // namespace camhead::kernels
