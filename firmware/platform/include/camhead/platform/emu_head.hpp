// The emulated camera head: every model of an emu-* board, wired as the board says.
#pragma once

#include "camhead/calib/camera.hpp"
#include "camhead/capture/emu_v4l2.hpp"
#include "camhead/hal/emu/adv7511_model.hpp"
#include "camhead/hal/emu/camrx_model.hpp"
#include "camhead/hal/emu/capture_sink.hpp"
#include "camhead/hal/emu/event.hpp"
#include "camhead/hal/emu/gpio_sim.hpp"
#include "camhead/hal/emu/i2c_model.hpp"
#include "camhead/hal/emu/imx219_model.hpp"
#include "camhead/hal/emu/memory.hpp"
#include "camhead/hal/emu/pca9548.hpp"
#include "camhead/hal/emu/register_file.hpp"
#include "camhead/hal/emu/scanout_model.hpp"
#include "camhead/hal/emu/spi_model.hpp"
#include "camhead/hal/emu/stitcher_model.hpp"
#include "camhead/hal/emu/sysmon_model.hpp"
#include "camhead/hal/emu/vtc_model.hpp"
#include "camhead/platform/platform.hpp"

#include <map>

namespace camhead::platform {

// A fault the emulated head plays (camheadd --inject). Frames count from 1
// (the first frame sync delivered while streaming).
struct EmuFault {
    enum class Kind { sensorNack, sensorDie, i2cStuck, lutCrc, frameTimeout, designMismatch };
    Kind kind = Kind::sensorNack;
    int camera = -1;          // sensor slot
    std::string bus;          // i2c-stuck
    std::uint64_t frame = 0;  // sensor-die, i2c-stuck, frame-timeout
    std::string spec;         // as given
};

// "sensor-nack:CAM", "sensor-die:CAM@FRAME", "i2c-stuck:BUS@FRAME", "lut-crc",
// "frame-timeout:CAM@FRAME", "design-mismatch"; errors name the spec.
// On a kernel-driven (v4l2) slot the camera's nodes are missing (sensor-nack),
// the device is unplugged (sensor-die: every call answers ENODEV) or its next
// wait for a frame runs out (frame-timeout).
Result<EmuFault> parseFault(std::string_view spec);

// What the emulated sensors look at and how they behave.
struct EmuOptions {
    std::shared_ptr<const hal::emu::RadianceMap> scene; // null: darkness
    // The scene turns about the world z axis (up) at this rate in degrees per
    // second of virtual time, counter-clockwise seen from above (0: static).
    double sceneYawRateDegPerS = 0;
    hal::emu::SensorPhysics physics;
    bool bayer = true;
    std::vector<EmuFault> faults;
    // The rig the sensors render through; empty: the board's. The firmware keeps using the
    // board's (nominal) rig, so the two differ as a real head differs from its CAD numbers.
    std::filesystem::path truthRig;
};

// The design id the PL reports under the design-mismatch fault.
constexpr std::uint32_t mismatchedDesignId(std::uint32_t id) { return id ^ 0x000000ffu; }

// A sensor's frames go to its receiver at the sensor's frame period, in
// virtual time, while it streams; each delivered frame set raises the sysid
// interrupt (frame sync). Waiting on an event lets that time run.
class EmuHead final : public Platform {
public:
    // Builds the models; fails when the board asks for something not modelled
    // (an unknown part, a duplicate address) or the rig does not load.
    static Result<std::unique_ptr<EmuHead>> create(const board::Board& board,
                                                   const EmuOptions& options = {});

    bool emulated() const override { return true; }
    Result<hal::MmioWindow*> window(const std::string& instance) override;
    Result<hal::EventSource*> irq(const std::string& instance) override;
    Result<hal::I2cBus*> i2c(const std::string& bus) override;
    Result<hal::SpiDevice*> spi(const std::string& device) override;
    hal::GpioProvider& gpio() override { return gpio_; }
    hal::DmaAllocator& dma() override { return *dma_; }
    hal::Clock& clock() override { return clock_; }
    capture::V4l2Io& v4l2() override { return v4l2_; }

    // Emulation-only access for tests and inventories.
    hal::emu::VirtualClock& virtualClock() { return clock_; }
    hal::emu::GpioSim& gpioSim() { return gpio_; }
    hal::emu::EmuI2cBus* emuI2c(const std::string& bus);
    hal::emu::RegisterFileModel* ipModel(const std::string& instance);
    hal::emu::Imx219Model* sensorModel(int slot);
    // The emulated kernel camera of a v4l2 slot (null for PL-received slots).
    capture::EmuV4l2* emuCamera(int slot);
    hal::emu::EmuMemory& memory() { return *memory_; }
    hal::emu::CamrxModel* receiverModel(const std::string& instance);
    hal::emu::StitcherModel* stitcherModel() { return stitcher_; }
    // The HDMI output path (the timing controller drives the scan-out) and
    // the system monitor; null when the design has no such instance.
    hal::emu::VtcModel* vtcModel() { return vtc_; }
    hal::emu::ScanoutModel* scanoutModel() { return scanout_; }
    hal::emu::SysmonModel* sysmonModel() { return sysmon_; }
    // The board's HDMI transmitter, its virtual monitor and the capture sink (null without "hdmi").
    hal::emu::Adv7511Model* adv7511Model() { return hdmi_.get(); }
    hal::emu::HdmiCaptureSink* hdmiSink() { return hdmiSink_.get(); }

    // Frames delivered so far, and the last per-camera capture problems.
    std::uint64_t framesDelivered() const { return framesDelivered_; }
    const std::map<int, std::string>& captureErrors() const { return captureErrors_; }

private:
    EmuHead(board::Board board, const regs::Design& design, EmuOptions options);
    Status build();
    Status attachOptics();
    void scheduleFrame();
    void deliverFrame();
    Status buildIpCores();
    Status buildI2c();
    Status buildSensors();
    Status buildKernelCamera(const board::SensorSlot& slot, const calib::Camera& calibrated);
    Status applyFaults();
    bool sensorDead(int slot, std::uint64_t frame) const;
    bool frameLost(int slot, std::uint64_t frame) const;

    hal::emu::VirtualClock clock_;
    capture::EmuV4l2Hub v4l2_;
    std::map<int, capture::EmuV4l2*> kernelCameras_;
    hal::emu::GpioSim gpio_;
    std::unique_ptr<hal::emu::EmuMemory> memory_;
    std::unique_ptr<hal::emu::EmuDmaAllocator> dma_;
    std::map<std::string, std::unique_ptr<hal::emu::RegisterFileModel>> ipModels_;
    std::map<std::string, std::unique_ptr<hal::emu::EmuMmioWindow>> windows_;
    std::map<std::string, std::unique_ptr<hal::emu::EmuEvent>> irqs_;
    std::map<std::string, std::unique_ptr<hal::emu::EmuI2cBus>> i2cBuses_;
    std::map<std::string, std::shared_ptr<hal::emu::Pca9548Model>> muxes_;
    std::map<int, std::shared_ptr<hal::emu::Imx219Model>> sensors_;
    std::map<std::string, hal::emu::CamrxModel*> receivers_;
    hal::emu::StitcherModel* stitcher_ = nullptr;
    hal::emu::VtcModel* vtc_ = nullptr;
    hal::emu::ScanoutModel* scanout_ = nullptr;
    hal::emu::SysmonModel* sysmon_ = nullptr;
    std::shared_ptr<hal::emu::Adv7511Model> hdmi_;
    std::unique_ptr<hal::emu::HdmiCaptureSink> hdmiSink_;
    EmuOptions options_;
    std::uint64_t framesDelivered_ = 0;
    std::map<int, std::string> captureErrors_;
    bool frameScheduled_ = false;
};

} // namespace camhead::platform
