// Streaming: sensors, receivers and the stitcher programmed from the rig; one panorama per frame sync.
#pragma once

#include "camhead/calib/rig.hpp"
#include "camhead/drivers/camrx.hpp"
#include "camhead/drivers/imx219.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/pipeline/exposure.hpp"

#include <functional>
#include <memory>
#include <vector>

namespace camhead::pipeline {

struct StreamConfig {
    lut::GridType projection = lut::GridType::equirect;
    int width = 2048;
    int height = 1024;
    lut::BlendMode blend = lut::BlendMode::feather;
    int k = 2;
    double exposureUs = 10'000; // exposure and gain of the first frame
    double gain = 1.0;
};

struct StepTiming {
    std::string step;
    hal::Nanos duration{0}; // platform clock (virtual on emulated boards: bus and sensor time)
    hal::Nanos wall{0};     // host CPU time spent (LUT builds, model work)
};

// Owns what streaming needs; start() programs everything, frame() waits for
// the next frame sync and stitches it.
class Streamer {
public:
    Streamer(platform::Platform& platform, BringupReport& bringup, calib::Rig rig);
    ~Streamer();

    Status start(const StreamConfig& config);
    // The controller run after every frame; without one the exposure stays
    // at StreamConfig::exposureUs/gain. May be replaced while streaming.
    void setExposureController(std::unique_ptr<ExposureController> controller);
    ExposureController* exposureController() const { return controller_.get(); }
    // Next panorama (RGB888 sRGB) into `out`; errors name the failing step.
    Status frame(image::Image8& out);
    Status stop();

    const std::vector<StepTiming>& steps() const { return steps_; }
    const lut::BuildStats& lutStats() const { return lutStats_; }
    std::size_t lutBytes() const { return lutBytes_; }
    std::uint64_t frames() const { return frames_; }
    // Per rig camera: the exposure and gain actually set (after clamping).
    const std::vector<double>& exposuresUs() const { return exposures_; }
    const std::vector<double>& gains() const { return gains_; }
    // Per rig camera: the statistics of the last frame as given to the controller.
    const std::vector<CameraFrameStats>& cameraStats() const { return stats_; }

private:
    struct Camera;
    Status time(const std::string& step, const std::function<Status()>& body);
    Status startSensors(const StreamConfig& config);
    Status startReceivers();
    Status buildAndLoadLut(const StreamConfig& config);
    Status startFrameSync();
    Status runExposureControl();

    platform::Platform& platform_;
    BringupReport& bringup_;
    calib::Rig rig_;
    std::vector<std::unique_ptr<Camera>> cameras_;
    std::unique_ptr<drivers::Pca9548> mux_;
    std::unique_ptr<drivers::StitcherDriver> stitcher_;
    std::vector<std::unique_ptr<hal::DmaBuffer>> buffers_;
    std::array<const hal::DmaBuffer*, 2> framebuffers_{};
    std::vector<StepTiming> steps_;
    lut::BuildStats lutStats_;
    std::size_t lutBytes_ = 0;
    std::uint64_t frames_ = 0;
    hal::Nanos framePeriod_{0};
    std::vector<double> exposures_;
    std::vector<double> gains_;
    std::vector<CameraFrameStats> stats_;
    std::unique_ptr<ExposureController> controller_;
};

} // namespace camhead::pipeline
