// A small emulated HDR head for tests and benchmarks: the ring8 rig at 1/8 resolution looking at an
// HDR map, mono sensors, the exposure controller in the loop and the stitcher model with its driver.
#pragma once

#include "camhead/calib/rig_import.hpp"
#include "camhead/drivers/stitcher.hpp"
#include "camhead/exposure/schedule.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/mmio_model.hpp"
#include "camhead/hal/emu/sensor_renderer.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/image/image.hpp"
#include "camhead/lut/lut_builder.hpp"
#include "camhead/lut/lut_file.hpp"
#include "camhead/platform/calibrated_optics.hpp"
#include "camhead/regs/regmap.hpp"

#include <filesystem>
#include <memory>
#include <stdexcept>

namespace camhead::exposure::test {

namespace emu = camhead::hal::emu;

// Reference exposure: scene radiance 1.0 reaches white at 10 ms, unity gain.
constexpr double kReferenceUs = 10000;

inline emu::RadianceMap loadHdrMap(const std::string& name)
{
    const auto file = std::filesystem::path(CAMHEAD_DATA_DIR) / "hdr" / (name + ".exr");
    auto image = image::readLinear(file);
    if (!image || image->channels != 3)
        throw std::runtime_error(file.string() + ": cannot read an RGB OpenEXR map");
    return emu::RadianceMap(image->width, image->height, std::move(image->samples));
}

struct HdrResult {
    drivers::StitcherFrameStats stats;
    double ratio = 1;
    std::vector<CameraExposure> exposures; // of the stitched frame
};

class HdrHead {
public:
    explicit HdrHead(int divisor = 8, int panoWidth = 256)
    {
        auto rig = calib::loadRig(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp" / "rigs" / "ring8-imx219.json",
                                  calib::RigFormat::camhead);
        if (!rig)
            throw std::runtime_error(rig.error().describe());
        for (auto& cam : rig->cameras) {
            const double s = 1.0 / divisor;
            cam.width = int(cam.width * s);
            cam.height = int(cam.height * s);
            cam.fx *= s;
            cam.fy *= s;
            cam.cx = (cam.cx + 0.5) * s - 0.5;
            cam.cy = (cam.cy + 0.5) * s - 0.5;
        }
        rig_ = *rig;
        auto grid = lut::PanoramaGrid::create(lut::PanoramaGrid::defaults(lut::GridType::equirect, panoWidth, panoWidth / 2));
        lut::BuildOptions options;
        options.blend = lut::BlendMode::feather;
        options.k = 2;
        auto built = lut::buildLut(rig_, *grid, options);
        if (!built)
            throw std::runtime_error(built.error().describe());
        lut_ = std::move(built->lut);
        auto bytes = lut::serializeLut(lut_);
        for (const auto& cam : rig_.cameras) {
            optics_.push_back(std::make_unique<platform::CalibratedOptics>(cam));
            renderers_.emplace_back();
        }
        camW_ = rig_.cameras[0].width;
        camH_ = rig_.cameras[0].height;
        camStride_ = std::uint32_t(camW_ * 6 + 63) / 64 * 64;
        for (std::size_t c = 0; c < rig_.cameras.size(); ++c)
            frames_.push_back(std::move(*dma_.allocate(std::size_t(camStride_) * std::size_t(camH_), "cam")));
        for (auto& fb : framebuffers_)
            fb = std::move(*dma_.allocate(std::size_t(panoWidth) * std::size_t(panoWidth / 2) * 3 + 4096, "fb"));
        check(driver_.loadLut(*bytes, 4));
        check(driver_.configureSources({camW_, camH_, camStride_, physics_.blackLevel, 10}));
        drivers::StitcherOutput out;
        out.framebuffers = {framebuffers_[0].get(), framebuffers_[1].get()};
        out.tonemap = drivers::Tonemap::reinhard;
        out.tonemapWhite = 4;
        check(driver_.configureOutput(out));
    }

    const lut::Lut& lut() const { return lut_; }
    int cameras() const { return int(rig_.cameras.size()); }
    drivers::StitcherDriver& driver() { return driver_; }
    emu::SensorPhysics& physics() { return physics_; }

    void view(const emu::RadianceMap& map)
    {
        for (std::size_t c = 0; c < renderers_.size(); ++c)
            renderers_[c].prepare(*optics_[c], &map, false);
    }

    // Renders every camera with its exposure into its source frame (mono code
    // in all three channels) and returns the receivers' statistics.
    std::vector<FrameStats> capture(std::uint64_t frame, const std::vector<CameraExposure>& exposures)
    {
        std::vector<FrameStats> stats;
        std::vector<std::uint16_t> raw(std::size_t(camW_) * std::size_t(camH_));
        for (std::size_t c = 0; c < renderers_.size(); ++c) {
            const ExposureSetting& s = exposures[c].setting;
            const double relative = s.exposureUs / kReferenceUs;
            renderers_[c].render(physics_, frame * 16 + c, [relative](int) { return relative; },
                                 s.analogGain * s.digitalGain, nullptr, raw);
            FrameStats st;
            st.frame = frame;
            st.black = physics_.blackLevel;
            double sum = 0;
            auto* out = static_cast<std::uint8_t*>(frames_[c]->cpu());
            for (int y = 0; y < camH_; ++y)
                for (int x = 0; x < camW_; ++x) {
                    const std::uint16_t v = raw[std::size_t(y) * std::size_t(camW_) + std::size_t(x)];
                    sum += v;
                    st.histogram[std::min<std::size_t>(v >> 4, 63)]++;
                    std::uint8_t* px = out + std::size_t(y) * camStride_ + std::size_t(x) * 6;
                    for (int ch = 0; ch < 3; ++ch) {
                        px[2 * ch] = std::uint8_t(v & 0xff);
                        px[2 * ch + 1] = std::uint8_t(v >> 8);
                    }
                }
            st.mean = sum / double(raw.size());
            stats.push_back(st);
        }
        return stats;
    }

    Status stitch(const std::vector<CameraExposure>& exposures)
    {
        std::vector<double> inverse;
        for (const auto& e : exposures)
            inverse.push_back(kReferenceUs / e.setting.total());
        if (auto s = driver_.setInverseExposures(inverse); !s)
            return s;
        std::vector<std::uint64_t> sources;
        for (const auto& f : frames_)
            sources.push_back(f->busAddress());
        return driver_.stitch(sources, hal::Nanos(1'000'000'000));
    }

    // Runs the controller for `frames` frames on the current view, stitches the last.
    HdrResult run(const ControllerConfig& config, int frames)
    {
        std::vector<ExposureClass> classes;
        ControllerConfig withPixels = config;
        if (config.hdr == HdrMode::pairs) {
            classes = assignClasses(buildOverlapGraph(lut_)).classes;
            withPixels.classPixels = classCoverage(lut_, classes);
        }
        auto ctl = ExposureController::create(withPixels, cameras(), classes);
        if (!ctl)
            throw std::runtime_error(ctl.error().describe());
        drivers::StitcherHdr hdr;
        hdr.enable = config.hdr == HdrMode::pairs;
        check(driver_.configureHdr(hdr));
        for (int f = 0; f < frames; ++f) {
            auto stats = capture(std::uint64_t(f), ctl->inEffect(std::uint64_t(f)));
            if (auto plan = ctl->onFrame(std::uint64_t(f), stats); !plan)
                throw std::runtime_error(plan.error().describe());
        }
        const auto& last = ctl->inEffect(std::uint64_t(frames));
        capture(std::uint64_t(frames), last);
        check(stitch(last));
        auto stats = driver_.frameStats();
        if (!stats)
            throw std::runtime_error(stats.error().describe());
        return {*stats, ctl->ratio(), last};
    }

    // Source frame of camera c (RGB48, stride sourceStride()) and its size.
    const std::uint8_t* source(int c) const { return static_cast<const std::uint8_t*>(frames_[std::size_t(c)]->cpu()); }
    std::uint32_t sourceStride() const { return camStride_; }
    int cameraWidth() const { return camW_; }
    int cameraHeight() const { return camH_; }

    const std::uint8_t* framebuffer() const
    {
        return static_cast<const std::uint8_t*>(framebuffers_[driver_.lastFramebuffer()]->cpu());
    }

private:
    static void check(const Status& s)
    {
        if (!s)
            throw std::runtime_error(s.error().describe());
    }

    calib::Rig rig_;
    lut::Lut lut_;
    emu::SensorPhysics physics_;
    std::vector<std::unique_ptr<platform::CalibratedOptics>> optics_;
    std::vector<emu::SensorRenderer> renderers_;
    int camW_ = 0, camH_ = 0;
    std::uint32_t camStride_ = 0;
    emu::EmuMemory memory_{0x1000'0000, 64u << 20};
    emu::EmuDmaAllocator dma_{memory_, 4096};
    emu::StitcherModel model_{"stitcher", *regs::findDesign("panohead")->findIpCore("stitcher"), memory_, 4, {}};
    emu::EmuMmioWindow window_{"stitcher", 0x10000, 0x43c90000, model_};
    drivers::StitcherDriver driver_{window_, nullptr, dma_};
    std::vector<std::unique_ptr<hal::DmaBuffer>> frames_;
    std::array<std::unique_ptr<hal::DmaBuffer>, 2> framebuffers_;
};

} // namespace camhead::exposure::test
