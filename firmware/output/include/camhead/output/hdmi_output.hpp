// The HDMI output: transmitter, timing controller and scan-out brought up from the monitor's EDID, with hot-plug.
#pragma once

#include "camhead/drivers/adv7511.hpp"
#include "camhead/drivers/scanout.hpp"
#include "camhead/drivers/vtc.hpp"
#include "camhead/hal/dma.hpp"
#include "camhead/output/layout.hpp"
#include "camhead/output/mode_select.hpp"

#include <functional>
#include <memory>
#include <optional>

namespace camhead::output {

struct HdmiOutputConfig {
    ModeRequest mode;
    FitMode fit = FitMode::letterbox;
    std::vector<RoiView> views; // non-empty: multi-view layout
    // hdmi:views=NAME,...: the multi-view layout with these camheadd --view pictures (the
    // stitcher's own view framebuffers) in the tiles, in this order.
    std::vector<std::string> viewNames;
};

struct HdmiHardware {
    drivers::Adv7511* transmitter = nullptr;
    drivers::VtcDriver* vtc = nullptr;
    drivers::ScanoutDriver* scanout = nullptr;
    hal::DmaAllocator* memory = nullptr; // the two framebuffers
};

drivers::VtcTiming toVtcTiming(const VideoTiming& timing);

// A scanned-out framebuffer as an RGB image (for PNGs of captured frames).
Result<image::Image8> framebufferToImage(std::span<const std::uint8_t> bytes, int width, int height,
                                         drivers::ScanoutFormat format);

class HdmiOutput {
public:
    using Log = std::function<void(const std::string&)>;

    HdmiOutput(const HdmiHardware& hardware, HdmiOutputConfig config, Log log = {});

    // Brings the output up when a monitor is attached; without one it waits
    // for a hot-plug (not an error). Errors name the step that failed.
    Status start();
    // Handles hot-plug: an unplug stops the scan-out and the timing; a plug
    // re-reads the EDID, picks a mode and restarts. Call once per frame.
    Status poll();
    // Composes the panorama into the back framebuffer and flips to it at
    // the next vertical blank; does nothing while no monitor is attached.
    Status present(const image::Image8& panorama, const lut::PanoramaGrid& grid);
    // The same with stitched views in the tiles (composeStitchedViews).
    Status presentViews(const image::Image8& panorama, std::span<const image::Image8* const> views);
    Status stop();

    bool running() const { return running_; }
    const std::optional<ModeChoice>& mode() const { return mode_; }
    const std::optional<Edid>& edid() const { return edid_; }
    std::uint64_t underruns() const { return underruns_; }
    std::uint64_t hotPlugs() const { return hotPlugs_; }

private:
    Status bringUp();
    Status shutDown();
    Status allocate(const VideoTiming& timing);
    Status show(const std::function<Status(Framebuffer&)>& draw);
    void note(const std::string& text) const;

    HdmiHardware hw_;
    HdmiOutputConfig config_;
    Log log_;
    bool running_ = false;
    std::optional<Edid> edid_;
    std::optional<ModeChoice> mode_;
    std::unique_ptr<hal::DmaBuffer> buffers_[2];
    std::uint32_t stride_ = 0;
    unsigned back_ = 1;
    std::uint64_t underruns_ = 0;
    std::uint64_t hotPlugs_ = 0;
};

} // namespace camhead::output
