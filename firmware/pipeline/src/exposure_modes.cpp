// Exposure modes for the daemon's pipeline: on, global, and HDR pairs from the LUT.
#include "camhead/pipeline/exposure_modes.hpp"

#include <algorithm>

namespace camhead::exposure {

PipelineExposure::PipelineExposure(ControllerConfig config, std::string spec,
                                   std::vector<ExposureClass> classes)
    : config_(std::move(config)), spec_(std::move(spec)), classes_(std::move(classes))
{
}

// The streamer's cameras' longest control delay (the properties table's, through their
// ports) is the schedule's latency: a plan made after frame N applies from N + delay.
void PipelineExposure::setControlDelay(int frames)
{
    if (config_.latencyFrames == frames)
        return;
    config_.latencyFrames = frames;
    controller_.reset(); // made again at the next update, with the new latency
}

std::vector<pipeline::ExposureRequest> PipelineExposure::update(
    std::uint64_t frame, std::span<const pipeline::CameraFrameStats> cameras)
{
    lastError_.clear();
    if (!controller_ || controller_->cameras() != int(cameras.size())) {
        auto made = exposure::ExposureController::create(config_, int(cameras.size()),
                                               classes_.size() == cameras.size() ? classes_ : std::vector<ExposureClass>{});
        if (!made) {
            lastError_ = made.error().message();
            // Unusable configuration (e.g. pairs without classes for this
            // camera count): hold a safe fixed exposure.
            ControllerConfig fallback;
            fallback.ae = AeMode::fixed;
            fallback.fixedExposureUs = config_.fixedExposureUs;
            made = exposure::ExposureController::create(fallback, std::max<int>(int(cameras.size()), 1));
        }
        controller_.emplace(std::move(*made));
        planned_ = controller_->initial().cameras;
    }
    if (frame > 0) {
        std::vector<FrameStats> stats(cameras.size());
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            stats[c].frame = frame;
            if (!cameras[c].up || !cameras[c].statsValid)
                continue; // zero pixels: skipped by the controller
            stats[c].mean = cameras[c].mean;
            stats[c].histogram = cameras[c].histogram;
            stats[c].clipHigh = cameras[c].clipHigh;
            stats[c].clipLow = cameras[c].clipLow;
        }
        auto plan = controller_->onFrame(frame, stats);
        if (!plan)
            lastError_ = plan.error().message();
        planned_ = controller_->inEffect(frame + 1);
    }
    std::vector<pipeline::ExposureRequest> requests;
    for (std::size_t c = 0; c < cameras.size(); ++c) {
        const auto& s = planned_[std::min(c, planned_.size() - 1)].setting;
        requests.push_back({s.exposureUs, s.analogGain * s.digitalGain});
    }
    return requests;
}

Status registerPipelineModes(const ControllerConfig& base)
{
    static bool done = false;
    if (done)
        return ok();
    for (const auto& [mode, usage, ae] :
         {std::tuple{"on", "on         auto-exposure per camera (mean target, highlight bound, damped)", AeMode::on},
          std::tuple{"global", "global     one auto-exposure for every camera (seamless LDR panoramas)", AeMode::global}}) {
        const AeMode m = ae;
        const std::string name = mode;
        auto s = pipeline::registerExposureMode(
            name, usage, [base, m, name](const std::string& arg) -> Result<std::unique_ptr<pipeline::ExposureController>> {
                if (!arg.empty())
                    return fail(Errc::invalid_argument, name + ":" + arg + ": '" + name + "' takes no argument");
                ControllerConfig config = base;
                config.ae = m;
                config.hdr = HdrMode::off;
                return std::make_unique<PipelineExposure>(config, name);
            });
        if (!s)
            return s;
    }
    done = true;
    return ok();
}

Result<std::unique_ptr<PipelineExposure>> makeHdrPairsController(ControllerConfig config,
                                                                 const lut::Lut& lut,
                                                                 ClassAssignment* assignment)
{
    config.hdr = HdrMode::pairs;
    const ClassAssignment a = assignClasses(buildOverlapGraph(lut));
    if (assignment)
        *assignment = a;
    if (a.classes.empty())
        return fail(Errc::invalid_argument, "--hdr pairs: the LUT names no cameras");
    config.classPixels = classCoverage(lut, a.classes);
    return std::make_unique<PipelineExposure>(config, "pairs:" + exposure::hdrRatioName(config), a.classes);
}

nlohmann::json hdrStatsJson(const PipelineExposure& exposure, const drivers::StitcherFrameStats& frame)
{
    nlohmann::json cameras = nlohmann::json::array();
    for (const auto& cam : exposure.planned())
        cameras.push_back({{"exposure_class", exposureClassName(cam.cls)},
                           {"exposure_us", cam.setting.exposureUs},
                           {"gain", cam.setting.analogGain * cam.setting.digitalGain}});
    return {{"clipped_high_fraction", frame.clippedHighFraction()},
            {"clipped_low_fraction", frame.clippedLowFraction()},
            {"dynamic_range_stops", frame.dynamicRangeStops()},
            {"hdr_ratio", exposure.ratio()},
            {"exposure", cameras}};
}

} // namespace camhead::exposure
