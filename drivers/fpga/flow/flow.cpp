// Flow driver on the generated flow register map.
#include "camhead/drivers/flow.hpp"

#include "camhead/regs/panohead/flow.hpp"
#include "camhead/regs/regmap.hpp"

#include <cmath>

namespace camhead::drivers {

namespace fl = regs::panohead::flow;

namespace {

Status writeAll(hal::MmioWindow& window, std::span<const std::pair<std::uint32_t, std::uint32_t>> writes)
{
    for (const auto& [offset, value] : writes)
        if (auto s = window.write32(offset, value); !s)
            return s;
    return ok();
}

std::string errCodeName(std::uint32_t value)
{
    if (const auto* design = regs::findDesign("panohead"))
        if (const auto* ip = design->findIpCore("flow"))
            if (const auto* reg = ip->findRegister("ERR_CODE"))
                if (const auto* field = reg->findField("CODE"))
                    if (const auto* e = field->findEnum(value))
                        return std::string(e->name);
    return "code " + std::to_string(value);
}

} // namespace

Status FlowDriver::configure(const FlowConfig& config)
{
    if (config.levels.empty() || config.levels.size() > 6)
        return fail(Errc::invalid_argument, "flow: LEVELS.COUNT " + std::to_string(config.levels.size()) +
                                                " is not 1 to 6");
    if (config.width <= 0 || config.height <= 0 || config.width > 0xffff || config.height > 0xffff)
        return fail(Errc::invalid_argument, "flow: SIZE " + std::to_string(config.width) + "x" +
                                                std::to_string(config.height) + " does not fit 16-bit fields");
    if (config.border > 15)
        return fail(Errc::invalid_argument, "flow: LEVELS.BORDER " + std::to_string(config.border) + " is above 15");
    if (config.iterations < 1 || config.iterations > 31)
        return fail(Errc::invalid_argument, "flow: LEVELS.ITERATIONS " + std::to_string(config.iterations) +
                                                " is not 1 to 31");
    std::vector<std::pair<std::uint32_t, std::uint32_t>> writes{
        {fl::SIZE::offset, fl::SIZE::WIDTH::make(std::uint32_t(config.width)) |
                               fl::SIZE::HEIGHT::make(std::uint32_t(config.height))},
        {fl::LEVELS::offset, fl::LEVELS::COUNT::make(std::uint32_t(config.levels.size())) |
                                 fl::LEVELS::BORDER::make(config.border) |
                                 fl::LEVELS::ITERATIONS::make(config.iterations) |
                                 fl::LEVELS::PROPAGATE_DELTAS::make(config.propagateDeltas ? 1 : 0)},
    };
    for (std::size_t l = 0; l < config.levels.size(); ++l) {
        const FlowLevel& level = config.levels[l];
        const std::string at = "flow: level " + std::to_string(l) + ": ";
        const double gamma = std::round(level.gamma * 4294967296.0);
        if (!(gamma >= 1) || gamma > 4294967295.0)
            return fail(Errc::invalid_argument, at + "LEVEL_GAMMA " + std::to_string(level.gamma) +
                                                    " is outside u0.32 (0, 1)");
        const double maxflow = std::round(level.maxflow * 16.0);
        if (!(maxflow >= 1) || maxflow > 64 * 16)
            return fail(Errc::invalid_argument, at + "LEVEL_PARAMS.MAXFLOW " + std::to_string(level.maxflow) +
                                                    " is outside 1/16..64 pixels");
        if (level.smoothIterations > 15)
            return fail(Errc::invalid_argument, at + "LEVEL_PARAMS.SMOOTH " +
                                                    std::to_string(level.smoothIterations) + " is above 15");
        writes.emplace_back(fl::LEVEL_GAMMA::offset(std::uint32_t(l)), std::uint32_t(gamma));
        writes.emplace_back(fl::LEVEL_PARAMS::offset(std::uint32_t(l)),
                            fl::LEVEL_PARAMS::MAXFLOW::make(std::uint32_t(maxflow)) |
                                fl::LEVEL_PARAMS::SMOOTH::make(level.smoothIterations));
    }
    if (auto s = writeAll(window_, writes); !s)
        return s;
    config_ = config;
    return ok();
}

Status FlowDriver::setOutput(hal::DmaBuffer& buffer, std::uint32_t stride)
{
    if (config_.width == 0)
        return fail(Errc::invalid_argument, "flow: configure the geometry before the output");
    const std::uint32_t minStride = (std::uint32_t(config_.width) * 4 + 63) / 64 * 64;
    if (stride == 0)
        stride = minStride;
    if (stride < std::uint32_t(config_.width) * 4 || stride % 64)
        return fail(Errc::invalid_argument, "flow: OUT_STRIDE " + std::to_string(stride) +
                                                " must be a multiple of 64 of at least " +
                                                std::to_string(config_.width * 4) + " bytes");
    const std::size_t bytes = std::size_t(stride) * std::size_t(config_.height);
    if (buffer.size() < bytes || buffer.busAddress() % 64)
        return fail(Errc::invalid_argument, "flow: OUT_ADDR buffer '" + buffer.name() + "' must be 64-byte aligned and hold " +
                                                std::to_string(bytes) + " bytes, it has " +
                                                std::to_string(buffer.size()));
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {fl::OUT_ADDR_LO::offset, std::uint32_t(buffer.busAddress())},
        {fl::OUT_ADDR_HI::offset, std::uint32_t(buffer.busAddress() >> 32)},
        {fl::OUT_STRIDE::offset, stride},
        {fl::IRQ_ENABLE::offset, fl::IRQ_ENABLE::DONE::make(1) | fl::IRQ_ENABLE::ERROR::make(1)},
    };
    if (auto s = writeAll(window_, writes); !s)
        return s;
    output_ = &buffer;
    outStride_ = stride;
    return ok();
}

Status FlowDriver::process(const FlowInput& input, hal::Nanos timeout)
{
    if (!output_)
        return fail(Errc::invalid_argument, "flow: set the output buffer before processing a frame");
    const std::pair<std::uint32_t, std::uint32_t> writes[] = {
        {fl::IN_ADDR_LO::offset, std::uint32_t(input.busAddress)},
        {fl::IN_ADDR_HI::offset, std::uint32_t(input.busAddress >> 32)},
        {fl::IN_STRIDE::offset, input.stride},
        {fl::IN_FORMAT::offset, fl::IN_FORMAT::PIXEL::make(static_cast<std::uint32_t>(input.pixel))},
        {fl::IRQ_STATUS::offset, 0xffffffffu},
    };
    if (auto s = writeAll(window_, writes); !s)
        return s;
    if (irq_)
        if (auto s = irq_->enable(); !s)
            return s;
    if (auto s = window_.write32(fl::CTRL::offset, fl::CTRL::START::make(1)); !s)
        return s;
    if (irq_)
        if (auto waited = irq_->wait(timeout); !waited)
            return fail(Error(waited.error()).context("flow: frame did not complete"));
    auto status = window_.read32(fl::STATUS::offset);
    if (!status)
        return fail(status.error());
    if (fl::STATUS::ERROR::get(*status)) {
        auto code = window_.read32(fl::ERR_CODE::offset);
        const auto value = code ? fl::ERR_CODE::CODE::get(*code) : 0xffu;
        return fail(value == fl::ERR_CODE::CODE::BAD_PARAMS || value == fl::ERR_CODE::CODE::BAD_GEOMETRY ||
                            value == fl::ERR_CODE::CODE::BAD_FORMAT
                        ? Errc::refused
                        : Errc::io,
                    "flow: frame stopped with ERR_CODE " + errCodeName(value));
    }
    if (!fl::STATUS::DONE::get(*status))
        return fail(Errc::timeout, "flow: STATUS " + hex(*status, 8) + " without DONE");
    return ok();
}

Status FlowDriver::clearState() { return window_.write32(fl::CTRL::offset, fl::CTRL::CLEAR_STATE::make(1)); }

Result<bool> FlowDriver::primed()
{
    auto status = window_.read32(fl::STATUS::offset);
    if (!status)
        return fail(status.error());
    return fl::STATUS::PRIMED::get(*status) != 0;
}

Result<FlowFrame> FlowDriver::readFlow()
{
    if (!output_)
        return fail(Errc::invalid_argument, "flow: no output buffer to read");
    const std::size_t bytes = std::size_t(outStride_) * std::size_t(config_.height);
    if (auto s = output_->syncForCpu(0, bytes); !s)
        return fail(s.error());
    FlowFrame frame{config_.width, config_.height, {}, {}};
    frame.u.resize(std::size_t(config_.width) * std::size_t(config_.height));
    frame.v.resize(frame.u.size());
    const std::uint8_t* base = output_->cpu();
    for (int y = 0; y < config_.height; ++y) {
        const std::uint8_t* line = base + std::size_t(y) * outStride_;
        for (int x = 0; x < config_.width; ++x) {
            const std::uint8_t* px = line + std::size_t(x) * 4;
            const auto cu = static_cast<std::int16_t>(std::uint16_t(px[0] | px[1] << 8));
            const auto cv = static_cast<std::int16_t>(std::uint16_t(px[2] | px[3] << 8));
            frame.u[std::size_t(y) * std::size_t(config_.width) + std::size_t(x)] = float(cu) / 64.0f;
            frame.v[std::size_t(y) * std::size_t(config_.width) + std::size_t(x)] = float(cv) / 64.0f;
        }
    }
    return frame;
}

Result<FlowPerf> FlowDriver::perf()
{
    return readPerfCounters(window_, {fl::PERF_CYCLES::offset, fl::PERF_DDR_RD_BYTES::offset,
                                      fl::PERF_DDR_WR_BYTES::offset, fl::PERF_FRAMES::offset});
}

} // namespace camhead::drivers
