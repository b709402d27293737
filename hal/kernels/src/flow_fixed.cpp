// The flow IP's fixed-point datapath: parameter checks and the fixed-point
// instantiation of the flow-filter pipeline.
#include "camhead/kernels/flow_fixed.hpp"

#include "camhead/kernels/flow_pipeline.hpp"

#include <cmath>
#include <string>

namespace camhead::kernels {

FlowParams FlowParams::forMaxflow(float maxflow, int levels)
{
    FlowParams p;
    for (int l = 0; l < levels; ++l) {
        const bool coarsest = l == levels - 1;
        FlowLevelParams lp;
        lp.gamma = (coarsest ? 250.0f : 100.0f) / (255.0f * 255.0f);
        lp.smoothIterations = coarsest ? 2 : 3;
        lp.maxflow = maxflow / float(1 << l);
        p.levels.push_back(lp);
    }
    return p;
}

std::string checkFlowParams(const FlowParams& params, int width, int height)
{
    const std::string levels = std::to_string(params.levels.size());
    if (params.levels.empty() || params.levels.size() > 6)
        return "flow: levels must be 1 to 6, got " + levels;
    if (params.threads < 1 || params.threads > 64)
        return "flow: threads must be 1 to 64, got " + std::to_string(params.threads);
    if (params.iterations < 1 || params.iterations > 32)
        return "flow: iterations must be 1 to 32, got " + std::to_string(params.iterations);
    if (params.finestLevel < 0 || params.finestLevel >= int(params.levels.size()))
        return "flow: finestLevel must be 0 to " + std::to_string(params.levels.size() - 1) + " for " + levels +
               " levels, got " + std::to_string(params.finestLevel);
    if (params.border < 0 || params.border > 16)
        return "flow: border must be 0 to 16 pixels, got " + std::to_string(params.border);
    const int minSide = 8 << (params.levels.size() - 1);
    if (width < minSide || height < minSide || width > 8192 || height > 8192)
        return "flow: image " + std::to_string(width) + "x" + std::to_string(height) + " is outside " +
               std::to_string(minSide) + "..8192 for " + levels + " levels";
    for (std::size_t l = 0; l < params.levels.size(); ++l) {
        const FlowLevelParams& lp = params.levels[l];
        const std::string at = "flow: level " + std::to_string(l) + ": ";
        if (!(lp.gamma > 0.0f) || !std::isfinite(lp.gamma))
            return at + "gamma must be positive, got " + std::to_string(lp.gamma);
        if (lp.smoothIterations < 0 || lp.smoothIterations > 16)
            return at + "smoothIterations must be 0 to 16, got " + std::to_string(lp.smoothIterations);
        if (!(lp.maxflow > 0.0f) || lp.maxflow > 64.0f)
            return at + "maxflow must be in (0, 64] pixels, got " + std::to_string(lp.maxflow);
    }
    return {};
}

struct FixedFlowKernel::State {
    FlowPipeline<std::int32_t, FixedFlowArith> pipeline;
    State(int width, int height, FlowParams params) : pipeline(width, height, std::move(params)) {}
};

std::expected<FixedFlowKernel, std::string> FixedFlowKernel::create(int width, int height, FlowParams params)
{
    if (std::string why = checkFlowParams(params, width, height); !why.empty())
        return std::unexpected(std::move(why));
    return FixedFlowKernel(std::make_unique<State>(width, height, std::move(params)));
}

FixedFlowKernel::FixedFlowKernel(std::unique_ptr<State> state) : state_(std::move(state)) {}
FixedFlowKernel::FixedFlowKernel(FixedFlowKernel&&) noexcept = default;
FixedFlowKernel& FixedFlowKernel::operator=(FixedFlowKernel&&) noexcept = default;
FixedFlowKernel::~FixedFlowKernel() = default;

std::expected<void, std::string> FixedFlowKernel::push(std::span<const std::uint8_t> grey, std::size_t stride)
{
    return state_->pipeline.push(grey, stride);
}

const Plane<std::int32_t>& FixedFlowKernel::flowU() const { return state_->pipeline.levels[0].flowU; }
const Plane<std::int32_t>& FixedFlowKernel::flowV() const { return state_->pipeline.levels[0].flowV; }
int FixedFlowKernel::width() const { return state_->pipeline.width; }
int FixedFlowKernel::height() const { return state_->pipeline.height; }
const FlowParams& FixedFlowKernel::params() const { return state_->pipeline.params; }
std::uint64_t FixedFlowKernel::frames() const { return state_->pipeline.frames; }

} // namespace camhead::kernels
