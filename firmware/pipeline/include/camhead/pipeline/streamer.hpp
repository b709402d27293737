// Streaming: sensors, receivers and the stitcher programmed from the rig; one panorama per frame sync.
//
// Every camera slot is a CameraPort (camera_port.hpp): a PL port (a CameraSensor of the
// slot's part on I2C or SPI, and its camrx receiver writing RGB48 into a DDR ring) or a
// kernel port (a capture::Source opened at bring-up, its frames imported into the slot's
// own ring in the receiver's layout). The streamer drives both the same way and never
// asks which: exposure requests go to the port, the exposure each frame reports is the
// one its statistics and the HDR merge use, a camera that stops delivering counts frame
// timeouts and one that is gone is dropped from the panorama.
#pragma once

#include "camhead/exposure/response.hpp"
#include "camhead/calib/rig.hpp"
#include "camhead/drivers/camrx.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/panorama_grid.hpp"
#include "camhead/pipeline/bringup.hpp"
#include "camhead/pipeline/camera_port.hpp"
#include "camhead/pipeline/exposure.hpp"
#include "camhead/pipeline/frame_sink.hpp"
#include "camhead/pipeline/lut_manager.hpp"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <vector>

namespace camhead::pipeline {

// --view NAME:YAW,PITCH,HFOV,WxH: a rectilinear view stitched from the camera frames after the
// panorama in every frame (its own LUT and framebuffers; ip/stitcher-jobs.md). Angles in radians.
struct ViewConfig {
    std::string name;
    double yaw = 0, pitch = 0, hfov = 0;
    int width = 0, height = 0;
    lut::GridParams grid() const; // the rectilinear grid (roll 0)
};

// At most this many views (each adds its pixels to the stitcher's frame: ip/stitcher-jobs.md).
inline constexpr std::size_t kMaxViews = 4;

// "NAME:YAW,PITCH,HFOV,WxH" (degrees; NAME 1..32 of [A-Za-z0-9_-]; yaw -180..180, pitch
// -90..90, hfov 1..150, size 16x8 up to the stitcher's max_out_width x max_out_height);
// the error names the part that is wrong.
Result<ViewConfig> parseView(std::string_view text);
// "YAW,PITCH,HFOV" (degrees, the same ranges) onto `view`: the control socket's set view.
Status parseViewPose(std::string_view text, ViewConfig& view);
// "NAME:YAW,PITCH,HFOV,WxH" back, with the angles in degrees.
std::string viewSpec(const ViewConfig& view);

struct StreamConfig {
    lut::GridType projection = lut::GridType::equirect;
    int width = 2048;
    int height = 1024;
    lut::BlendMode blend = lut::BlendMode::feather;
    // --blend multiband[:LEVELS]: the stitcher blends the LUT's contributions through
    // pyramids of this many levels (1..6; multiband.md); 0: the LUT's weighted sum.
    unsigned multibandLevels = 0;
    int k = 2;
    // --lat-range: the latitudes (radians) the equirect, cpd or cylinder grid spans;
    // unset: the projection's default (the full sphere, the cylinder's square pixels).
    std::optional<lut::LatitudeBand> latitudes;
    double exposureUs = 10'000; // exposure and gain of the first frame
    double gain = 1.0;
    // LUTs are cached here by calibration hash (of the cameras that are up)
    // and grid parameters; empty: always built.
    std::filesystem::path lutCache;
    // HDR merge in the stitcher (--hdr pairs): each frame is merged with
    // 1 / (exposure x gain) of every camera relative to 10000 us at gain 1.
    bool hdr = false;
    // --response: the camera response (camhead-calib response) the HDR merge inverts, as the
    // stitcher's one RESPONSE_DATA table shared by every camera; unset: the linear path.
    std::optional<exposure::ResponseCurve> response;
    drivers::Tonemap tonemap = drivers::Tonemap::clip; // --tonemap
    std::vector<ViewConfig> views;                      // --view, names unique
};

// --blend as written: "nearest", "feather", "gaussian" (the LUT's weights) or "multiband:L"
// (a Gaussian LUT blended through L pyramid levels).
std::string blendName(const StreamConfig& config);
// Parses a --blend value into config.blend and config.multibandLevels ("multiband" is
// "multiband:4"); the error names the value and what is accepted.
Status parseBlend(std::string_view text, StreamConfig& config);

const char* cameraStateName(CameraState state);

struct CameraStatus {
    int slot = 0;
    CameraState state = CameraState::absent;
    double exposureUs = 0;
    double gain = 0;
    std::uint32_t frames = 0; // receiver FRAME_COUNT
    std::uint64_t errors = 0; // receiver error flags seen, failures
    std::string lastError;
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
    // The camera frames the last panorama was stitched from, in their ring slots (valid until
    // the next frame()), with the exposure and gain they were taken with.
    Result<SourceFrames> lastSources() const;
    Status stop();
    // Rebuilds and reloads the LUT with another blend mode, between frames.
    Status setBlend(lut::BlendMode blend);
    // The view `index`'s last frame (RGB888 sRGB) into `out`, after frame().
    Status viewFrame(std::size_t index, image::Image8& out) const;
    // Moves view `name` to the pose of `moved` (same size): its LUT is built on a thread of
    // its own while frames go on and swapped in at the start of the first frame() after it is
    // done (a frame never mixes two LUTs of a view); a later move of the same view replaces a
    // pending one (the superseded build finishes on its thread and is dropped: the frame loop
    // never waits for it). Refused (nothing changes) for an unknown name, and with Errc::busy
    // while kMaxSupersededMoves superseded builds are still running; a build that fails is a
    // "view_errors" event and the view keeps its pose and LUT.
    Status moveView(const std::string& name, const ViewConfig& moved);
    static constexpr std::size_t kMaxSupersededMoves = 2;
    // Per LUT job of the last frame (the panorama, then each view): size and PERF_*.
    const std::vector<drivers::StitcherJobPerf>& lastJobs() const;
    const StreamConfig& config() const { return config_; }
    // The frame-sync period (after start()).
    hal::Nanos framePeriod() const { return framePeriod_; }
    // Health events since the last call (name, message), each logged once by the caller.
    std::vector<std::pair<std::string, std::string>> takeEvents();

    const std::vector<StepTiming>& steps() const { return steps_; }
    const lut::BuildStats& lutStats() const { return luts_.stats(); }
    std::size_t lutBytes() const { return luts_.bytes(); }
    // The LUT in use (parsed from the file uploaded to the stitcher).
    Result<lut::Lut> lut() const;
    // The stitcher's HDR_STAT_* of the last frame (clipped and radiance range, before tone mapping).
    Result<drivers::StitcherFrameStats> frameStats();
    // Where the current LUT came from: "built", "built, cached in F" or "cache F".
    const std::string& lutSource() const { return luts_.source(); }
    std::uint64_t frames() const { return frames_; }
    // Per rig camera: the exposure and gain actually set (after clamping).
    const std::vector<double>& exposuresUs() const { return exposures_; }
    const std::vector<double>& gains() const { return gains_; }
    // Per rig camera: the statistics of the last frame as given to the controller.
    const std::vector<CameraFrameStats>& cameraStats() const { return stats_; }
    std::vector<CameraStatus> cameraStatus() const;
    // Fraction of panorama pixels some camera sees, with the cameras in the current LUT.
    double coverage() const;
    // Event counters ("receiver_errors", "sensor_failures", ...), each event counted once.
    const std::map<std::string, std::uint64_t>& health() const { return health_; }
    // Counts a health event (used by the loop and by fault handling).
    void count(const std::string& event, std::uint64_t n = 1) { health_[event] += n; }

private:
    Status time(const std::string& step, const std::function<Status()>& body);
    Status startSensors(const StreamConfig& config);
    Status startReceivers();
    Status buildAndLoadLut(const StreamConfig& config);
    Status buildLut(const StreamConfig& config);
    Status uploadLut();
    calib::Rig workingRig() const; // the rig's cameras that are up, slot order
    Status buildViews();          // every view's LUT and framebuffers, added to the stitcher
    // The panorama's and every view's LUT again (a camera dropped, the blend changed): all
    // built before any is uploaded, so a build that fails leaves every LUT as it was;
    // `committed` says the upload began (a failure then leaves them part new).
    Status rebuildAllLuts(bool& committed);
    Status reloadViewLuts();      // every view's LUT uploaded again as it is (after a LUT CRC error)
    Status rebuildLut(const std::string& why, bool& committed); // rebuildAllLuts, timed as a step
    int maxK() const;
    void event(const std::string& name, const std::string& message);
    Status startFrameSync();
    Status setInverseExposures();
    Status runExposureControl();
    Status checkHealth(std::uint64_t frame); // the frame (1, 2, ...) just stitched or being waited for
    Status nextFrameSync(hal::EventSource& irq);
    int controlDelay() const;
    void dropCamera(CameraPort& camera, const std::string& why, std::string& lost);
    Status rebuildWithout(const std::string& lost);

    platform::Platform& platform_;
    BringupReport& bringup_;
    calib::Rig rig_;
    std::vector<std::unique_ptr<CameraPort>> cameras_;
    std::unique_ptr<MuxSet> muxes_; // one switch driver per mux of the board
    std::unique_ptr<drivers::StitcherDriver> stitcher_;
    std::unique_ptr<drivers::SysidDriver> sysid_; // the frame-sync generator
    std::vector<std::unique_ptr<hal::DmaBuffer>> buffers_;
    std::array<const hal::DmaBuffer*, 2> framebuffers_{};
    std::vector<StepTiming> steps_;
    std::uint64_t frames_ = 0;
    hal::Nanos framePeriod_{0};
    std::vector<double> exposures_;
    std::vector<double> gains_;
    std::vector<CameraFrameStats> stats_;
    struct Stitched { // a source of the last panorama
        std::size_t camera;
        std::uint64_t address;
        double exposureUs, gain;
    };
    std::vector<Stitched> stitched_;
    std::unique_ptr<ExposureController> controller_;
    std::map<std::string, std::uint64_t> health_;
    StreamConfig config_;
    LutManager luts_; // build, cache, upload
    struct PendingView; // a move's LUT being built (views.cpp)
    struct View {
        ViewConfig config;
        LutManager luts;
        std::array<const hal::DmaBuffer*, 2> framebuffers{};
        std::shared_ptr<PendingView> pending;
    };
    Status swapPendingViews(); // at a frame's start: the moves whose LUT is built
    Status startMove(View& view, const ViewConfig& target);
    std::vector<View> views_;
    std::vector<std::shared_ptr<PendingView>> superseded_; // builds still running, result unused
    std::vector<std::pair<std::string, std::string>> events_;
};

} // namespace camhead::pipeline
