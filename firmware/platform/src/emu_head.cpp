// Wiring of the emulated head from a board description.
#include "camhead/platform/emu_head.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "camhead/board/ddr.hpp"
#include "camhead/calib/rig_import.hpp"
#include "camhead/calib/rig_perturb.hpp"
#include "camhead/platform/calibrated_optics.hpp"
#include "camhead/hal/emu/flow_model.hpp"
#include "camhead/hal/rtl/cosim.hpp"
#include "camhead/regs/panohead/stitcher.hpp"
#include "camhead/regs/panohead/sysid.hpp"
#if CAMHEAD_HAVE_COSIM
#include "camhead/platform/rtl/verilator_backend.hpp"
#endif

#include <cstdio>

#include <numbers>
#include <optional>
#include <thread>
#include <utility>

namespace camhead::platform {

using namespace hal::emu;
using namespace std::chrono_literals;
using hal::Nanos;
namespace sysid = regs::panohead::sysid;

EmuHead::EmuHead(board::Board board, const regs::Design& design, EmuOptions options)
    : Platform(std::move(board), design), options_(std::move(options))
{
    if (options_.scene && options_.sceneYawRateDegPerS != 0.0) { // the world turns in virtual time
        auto turning = std::make_shared<RadianceMap>(*options_.scene);
        const double radPerNs = options_.sceneYawRateDegPerS * (std::numbers::pi / 180.0) * 1e-9;
        turning->setYaw([this, radPerNs] { return radPerNs * double(clock_.now().count()); });
        options_.scene = std::move(turning);
    }
}

EmuHead::~EmuHead()
{
    if (cosim_ && std::getenv("CAMHEAD_COSIM_STATS"))
        std::fprintf(stderr, "%s\n", cosim_->summary().c_str());
    cosimCores_.clear(); // before the backend and the memory they use
}

Result<std::unique_ptr<EmuHead>> EmuHead::create(const board::Board& board,
                                                 const EmuOptions& options)
{
    const regs::Design* design = regs::findDesign(board.design);
    if (!design)
        return fail(Errc::not_found, board.name + ": unknown PL design " + board.design);
    std::unique_ptr<EmuHead> head(new EmuHead(board, *design, options));
    if (auto status = head->build(); !status)
        return fail(Error(status.error()).context(board.name));
    return head;
}

Status EmuHead::build()
{
    memory_ = std::make_unique<EmuMemory>(board().memory.emuBase, board().memory.emuSize);
    if (memory_->size() == 0)
        return fail(Errc::no_memory, "cannot reserve " + std::to_string(board().memory.emuSize) +
                                         " bytes of emulated DDR");
    dma_ = std::make_unique<EmuDmaAllocator>(*memory_);
    for (const auto& line : board().gpioLines)
        if (auto status = gpio_.addLine(line.chip, line.line, 0); !status)
            return status;
    if (auto status = buildIpCores(); !status)
        return status;
    if (auto status = buildI2c(); !status)
        return status;
    if (board().hdmi) { // HDMI transmitter on its bus, the virtual monitor, the capture sink
        const auto& hdmi = *board().hdmi;
        auto monitor = std::make_shared<VirtualMonitor>();
        if (!hdmi.emuMonitorEdid.empty()) {
            auto loaded = VirtualMonitor::fromFile(hdmi.emuMonitorEdid);
            if (!loaded)
                return fail(loaded.error());
            *monitor = std::move(*loaded);
        }
        auto& bus = *i2cBuses_.at(hdmi.bus);
        hdmi_ = std::make_shared<Adv7511Model>("hdmi", bus.root(), monitor);
        if (auto s = bus.root().attach(hdmi.address, hdmi_); !s)
            return s;
        if (const auto* line = board().findGpio(hdmi.hpdGpio)) {
            if (auto s = gpio_.drive(line->chip, line->line, 1); !s)
                return s;
            monitor->onHotPlug([this, chip = line->chip, name = line->line](bool connected) {
                (void)gpio_.drive(chip, name, connected ? 1 : 0);
            });
        }
        if (vtc_ && scanout_)
            hdmiSink_ = std::make_unique<HdmiCaptureSink>(*vtc_, *scanout_, hdmi_.get());
    }
    if (auto status = buildSensors(); !status)
        return status;
    if (auto status = applyFaults(); !status)
        return status;
    built_ = true;
    return attachOptics();
}

// A board with "cosim": the backend's simulated core of the instance, when it has one.
Status EmuHead::buildCosimCore(const regs::Instance& instance)
{
    const std::string name(instance.name);
    EmuEvent* irq = nullptr;
    if (instance.irq >= 0)
        irq = (irqs_[name] = std::make_unique<EmuEvent>(name, clock_)).get();
    // The board's DDR (memory.ddr) at the design's AXI clock: the co-simulated ports' timing.
    std::optional<hal::rtl::DdrTiming> ddr;
    if (const auto* preset = board::findDdrPreset(board().memory.ddr))
        ddr = hal::rtl::DdrTiming::fromPeak(preset->peakBytesPerSecond(),
                                            double(design().capability("axi_clock_hz").value_or(100'000'000)));
    hal::rtl::CoreSite site{instance, design(), *memory_,
                            [irq] {
                                if (irq)
                                    irq->raise();
                            },
                            ddr};
    auto core = cosim_->make(site);
    if (!core)
        return fail(core.error());
    if (*core)
        cosimCores_[name] = std::move(*core);
    else if (irq)
        irqs_.erase(name); // the model's own below
    return ok();
}

Status EmuHead::buildIpCores()
{
    if (board().cosim == board::Board::Cosim::verilator) {
#if CAMHEAD_HAVE_COSIM
        cosim_ = rtl::makeVerilatorBackend();
#else
        return fail(Errc::unsupported, "this build has no RTL co-simulation; configure with -DCAMHEAD_RTL=ON");
#endif
    }
    for (const auto& instance : design().instances) {
        const std::string name(instance.name);
        if (cosim_) {
            if (auto s = buildCosimCore(instance); !s)
                return s;
            if (cosimCores_.count(name))
                continue;
        }
        std::unique_ptr<RegisterFileModel> model;
        if (instance.ip->name == "camrx") {
            auto rx = std::make_unique<CamrxModel>(name, *instance.ip, *memory_);
            receivers_[name] = rx.get();
            model = std::move(rx);
        } else if (instance.ip->name == "stitcher") {
            auto* irq = instance.irq >= 0
                            ? (irqs_[name] = std::make_unique<EmuEvent>(name, clock_)).get()
                            : nullptr;
            auto st = std::make_unique<StitcherModel>(
                name, *instance.ip, *memory_, design().capability("max_contributions").value_or(1),
                [irq] {
                    if (irq)
                        irq->raise();
                });
            stitcher_ = st.get();
            model = std::move(st);
        } else if (instance.ip->name == "vtc") {
            auto vtc = std::make_unique<VtcModel>(name, *instance.ip, clock_);
            vtc_ = vtc.get();
            model = std::move(vtc);
        } else if (instance.ip->name == "scanout") {
            auto scanout = std::make_unique<ScanoutModel>(name, *instance.ip, *memory_);
            scanout_ = scanout.get();
            model = std::move(scanout);
        } else if (instance.ip->name == "sysmon") {
            auto sysmon = std::make_unique<SysmonModel>(name, *instance.ip);
            sysmon_ = sysmon.get();
            model = std::move(sysmon);
        } else if (instance.ip->name == "flow") {
            auto* irq = instance.irq >= 0
                            ? (irqs_[name] = std::make_unique<EmuEvent>(name, clock_)).get()
                            : nullptr;
            model = std::make_unique<FlowModel>(
                name, *instance.ip, *memory_, design().capability("max_out_width").value_or(4096),
                design().capability("max_out_height").value_or(2048), [irq] {
                    if (irq)
                        irq->raise();
                });
        } else {
            model = std::make_unique<RegisterFileModel>(name, *instance.ip);
        }
        // The bitstream the emulated board "loads" is the one its manifest names.
        if (instance.ip->name == "sysid") {
            if (auto s = model->hwSet("DESIGN_ID", design().id); !s)
                return s;
            if (auto s = model->hwSet("VERSION", design().version); !s)
                return s;
        }
        windows_[name] = std::make_unique<EmuMmioWindow>(name, instance.size, instance.base, *model);
        if (instance.irq >= 0 && !irqs_.count(name))
            irqs_[name] = std::make_unique<EmuEvent>(name, clock_);
        ipModels_[name] = std::move(model);
    }
    // The scan-out follows the timing controller's frame starts.
    if (vtc_ && scanout_)
        vtc_->onFrameStart([s = scanout_](int width, int height) { s->frameStart(width, height); });
    return ok();
}

Status EmuHead::buildI2c()
{
    for (const auto& bus : board().i2cBuses)
        i2cBuses_[bus.name] = std::make_unique<EmuI2cBus>(bus.name, bus.clockHz, clock_);
    for (const auto& desc : board().muxes) {
        auto mux = std::make_shared<Pca9548Model>(desc.name);
        if (auto s = i2cBuses_.at(desc.bus)->root().attachMux(desc.address, mux); !s)
            return s;
        if (!desc.resetGpio.empty()) {
            const auto* line = board().findGpio(desc.resetGpio);
            mux->setResetPin(0);
            auto s = gpio_.listen(line->chip, line->line,
                                  [m = mux.get()](int level) { m->setResetPin(level); });
            if (!s)
                return s;
        }
        muxes_[desc.name] = std::move(mux);
    }
    return ok();
}

Status EmuHead::buildSensors()
{
    for (const auto& slot : board().sensors) {
        if (slot.capture.backend != board::CaptureDesc::Backend::fpga)
            continue; // a kernel-driven camera: built with its optics (buildKernelCamera)
        if (slot.part == "cmv12000") {
            if (auto s = buildCmv12000(slot); !s)
                return s;
            continue;
        }
        if (slot.part != "imx219")
            return fail(Errc::unsupported, "camera slot " + std::to_string(slot.slot) + ": part " +
                                               slot.part + " has no emulated model yet");
        auto sensor = std::make_shared<Imx219Model>("cam" + std::to_string(slot.slot), clock_);
        I2cSegment* segment = &i2cBuses_.at(slot.bus)->root();
        if (!slot.mux.empty())
            segment = &muxes_.at(slot.mux)->channel(static_cast<std::size_t>(slot.muxChannel));
        if (auto s = segment->attach(slot.address, sensor); !s)
            return s;
        auto wire = [this, &sensor](const std::string& lineName, auto setter) -> Status {
            if (lineName.empty()) {
                (sensor.get()->*setter)(1); // tied high on the board
                return ok();
            }
            const auto* line = board().findGpio(lineName);
            return gpio_.listen(line->chip, line->line,
                                [s = sensor.get(), setter](int level) { (s->*setter)(level); });
        };
        if (auto s = wire(slot.powerGpio, &Imx219Model::setPowerPin); !s)
            return s;
        if (auto s = wire(slot.resetGpio, &Imx219Model::setXclrPin); !s)
            return s;
        sensors_[slot.slot] = std::move(sensor);
    }
    return ok();
}

// A CMV12000 on its SPI device (the board's mode, clock and word size), its supply and
// SYS_RES_N on the slot's lines (tied high without one); FRAME_REQ follows the frame sync
// (deliverFrame). The array is the slot's emu_array, else the part's.
Status EmuHead::buildCmv12000(const board::SensorSlot& slot)
{
    const board::SpiDesc* desc = nullptr;
    for (const auto& spi : board().spiDevices)
        if (spi.name == slot.bus)
            desc = &spi;
    if (!desc)
        return fail(Errc::not_found, "camera slot " + std::to_string(slot.slot) + ": no SPI device " + slot.bus);
    if (spiDevices_.count(slot.bus))
        return fail(Errc::invalid_argument, "camera slot " + std::to_string(slot.slot) + ": SPI device " + slot.bus +
                                                " already has a sensor");
    Cmv12000Geometry array;
    if (slot.emuArray)
        array = {slot.emuArray->first, slot.emuArray->second};
    auto sensor = std::make_shared<Cmv12000Model>("cam" + std::to_string(slot.slot), clock_, array);
    auto device = std::make_unique<EmuSpiDevice>(slot.bus, hal::SpiConfig{desc->mode, desc->speedHz, desc->bitsPerWord},
                                                 sensor, clock_);
    for (auto [lineName, setter] : {std::pair{&slot.powerGpio, &Cmv12000Model::setPowerPin},
                                    std::pair{&slot.resetGpio, &Cmv12000Model::setResetPin}}) {
        if (lineName->empty()) {
            (sensor.get()->*setter)(1); // tied high on the board
            continue;
        }
        const auto* line = board().findGpio(*lineName);
        if (auto s = gpio_.listen(line->chip, line->line, [m = sensor.get(), setter](int level) { (m->*setter)(level); });
            !s)
            return s;
    }
    spiDevices_[slot.bus] = std::move(device);
    cmvSensors_[slot.slot] = std::move(sensor);
    return ok();
}

bool EmuHead::sensorDead(int slot, std::uint64_t frame) const
{
    for (const auto& f : options_.faults)
        if (f.kind == EmuFault::Kind::sensorDie && f.camera == slot && frame >= f.frame)
            return true;
    return false;
}

bool EmuHead::frameLost(int slot, std::uint64_t frame) const
{
    for (const auto& f : options_.faults)
        if (f.kind == EmuFault::Kind::frameTimeout && f.camera == slot && frame == f.frame)
            return true;
    return false;
}

namespace {

// stuck-low and ignore-writes: the window of an IP instance with bits forced to 0 and writes lost.
class FaultyWindow final : public hal::MmioWindow {
public:
    explicit FaultyWindow(hal::MmioWindow& inner)
        : MmioWindow(inner.name(), inner.size(), inner.physBase()), inner_(inner)
    {
    }
    void stickLow(std::uint32_t offset, std::uint32_t mask) { stuckLow_[offset] |= mask; }
    void ignoreWrites(std::uint32_t offset) { ignored_.push_back(offset); }

private:
    Result<std::uint32_t> doRead32(std::uint64_t offset) override
    {
        auto value = inner_.read32(offset);
        if (!value)
            return value;
        if (auto it = stuckLow_.find(std::uint32_t(offset)); it != stuckLow_.end())
            return *value & ~it->second;
        return value;
    }
    Status doWrite32(std::uint64_t offset, std::uint32_t value) override
    {
        if (std::find(ignored_.begin(), ignored_.end(), std::uint32_t(offset)) != ignored_.end())
            return ok();
        if (auto it = stuckLow_.find(std::uint32_t(offset)); it != stuckLow_.end())
            value &= ~it->second;
        return inner_.write32(offset, value);
    }

    hal::MmioWindow& inner_;
    std::map<std::uint32_t, std::uint32_t> stuckLow_; // offset -> mask forced to 0
    std::vector<std::uint32_t> ignored_;
};

} // namespace

Status EmuHead::applyFaults()
{
    // The faults given at creation; kernel cameras built without their node already (sensor-nack).
    for (auto& fault : std::exchange(options_.faults, {}))
        if (auto s = inject(fault); !s)
            return s;
    return ok();
}

Status EmuHead::inject(const EmuFault& fault)
{
    if (auto s = checkFault(fault, board(), design()); !s)
        return fail(s.error().code(), "fault " + s.error().message());
    if (auto s = applyFault(fault); !s)
        return s;
    options_.faults.push_back(fault);
    return ok();
}

Status EmuHead::addFaultHook(I2cSegment& segment, std::uint8_t address, I2cFaultHook hook)
{
    auto& list = faultHooks_[{&segment, address}];
    if (!list) {
        list = std::make_shared<std::vector<I2cFaultHook>>();
        if (auto s = segment.setFaultHook(address, [list = list](const hal::I2cMessage& m) {
                for (const auto& h : *list)
                    if (auto f = h(m); f != I2cFault::none)
                        return f;
                return I2cFault::none;
            });
            !s) {
            faultHooks_.erase({&segment, address});
            return s;
        }
    }
    list->push_back(std::move(hook));
    return ok();
}

// Several faults may hit one SPI device: its hooks run in order, the first that fires wins.
Status EmuHead::addSpiFaultHook(const std::string& device, SpiFaultHook hook)
{
    auto* spi = emuSpi(device);
    if (!spi)
        return fail(Errc::not_found, "no emulated SPI device " + device);
    auto& list = spiFaultHooks_[device];
    if (!list) {
        list = std::make_shared<std::vector<SpiFaultHook>>();
        spi->setFaultHook([list = list](std::span<const std::uint8_t> tx) {
            for (const auto& h : *list)
                if (auto f = h(tx); f != SpiFault::none)
                    return f;
            return SpiFault::none;
        });
    }
    list->push_back(std::move(hook));
    return ok();
}

Status EmuHead::applyFault(const EmuFault& fault)
{
    const board::SensorSlot* slot = nullptr;
    if (fault.camera >= 0) {
        for (const auto& s : board().sensors)
            if (s.slot == fault.camera)
                slot = &s;
        if (!slot)
            return fail(Errc::not_found, "fault " + fault.spec + ": no camera slot " +
                                             std::to_string(fault.camera) + " on the board");
        if (slot->capture.backend != board::CaptureDesc::Backend::fpga) {
            // Kernel cameras play their faults themselves (buildKernelCamera, deliverFrame);
            // a missing node can only be missing from the start.
            if (fault.kind == EmuFault::Kind::sensorNack && built_)
                return fail(Errc::unsupported, "fault " + fault.spec +
                                                   ": on a kernel-driven slot sensor-nack is given when the head is built");
            return ok();
        }
    }
    if (slot && slot->busKind == board::SensorBus::spi) { // a SPI sensor: its device's MISO
        const int cam = fault.camera;
        switch (fault.kind) {
        case EmuFault::Kind::sensorNack:
            return addSpiFaultHook(slot->bus, [](std::span<const std::uint8_t>) { return SpiFault::no_response; });
        case EmuFault::Kind::sensorCorrupt:
            return addSpiFaultHook(slot->bus, [](std::span<const std::uint8_t>) { return SpiFault::corrupt_read; });
        case EmuFault::Kind::sensorDie:
            return addSpiFaultHook(slot->bus, [this, cam](std::span<const std::uint8_t>) {
                return sensorDead(cam, framesDelivered_ + 1) ? SpiFault::no_response : SpiFault::none;
            });
        default:
            break; // frame-timeout: played in deliverFrame()
        }
    }
    auto segmentOf = [this](const board::SensorSlot& s) -> I2cSegment& {
        if (s.mux.empty())
            return i2cBuses_.at(s.bus)->root();
        return muxes_.at(s.mux)->channel(static_cast<std::size_t>(s.muxChannel));
    };
    // "IP.REG": the model or window of IP and the register.
    const auto dot = fault.target.find('.');
    const std::string instance = fault.target.substr(0, dot);
    const std::string reg = dot == std::string::npos ? "" : fault.target.substr(dot + 1);
    switch (fault.kind) {
    case EmuFault::Kind::designMismatch:
        return ipModel("sysid")->hwSet("DESIGN_ID", mismatchedDesignId(design().id));
    case EmuFault::Kind::sensorNack:
        return addFaultHook(segmentOf(*slot), slot->address,
                            [](const hal::I2cMessage&) { return I2cFault::no_response; });
    case EmuFault::Kind::sensorCorrupt: // writes still land; what the master reads is inverted
        return addFaultHook(segmentOf(*slot), slot->address, [](const hal::I2cMessage& m) {
            return m.direction == hal::I2cMessage::Direction::write ? I2cFault::none : I2cFault::corrupt_read;
        });
    case EmuFault::Kind::sensorDie: {
        const int cam = fault.camera;
        return addFaultHook(segmentOf(*slot), slot->address, [this, cam](const hal::I2cMessage&) {
            return sensorDead(cam, framesDelivered_ + 1) ? I2cFault::no_response : I2cFault::none;
        });
    }
    case EmuFault::Kind::i2cStuck: {
        auto* bus = emuI2c(fault.bus);
        if (!bus)
            return fail(Errc::not_found, "fault " + fault.spec + ": no I2C bus " + fault.bus + " on the board");
        const auto* line = board().findGpio(i2cRecoveryLine(fault.bus));
        if (!line)
            return fail(Errc::not_found, "fault " + fault.spec + ": the board has no recovery GPIO line " +
                                             i2cRecoveryLine(fault.bus) + " for bus " + fault.bus);
        // A sensor on the bus holds SDA low once the fault's frame is reached.
        auto fired = std::make_shared<bool>(false);
        const std::uint64_t frame = fault.frame;
        for (const auto& s : board().sensors)
            if (s.bus == fault.bus && s.busKind == board::SensorBus::i2c &&
                s.capture.backend == board::CaptureDesc::Backend::fpga)
                if (auto added = addFaultHook(segmentOf(s), s.address, [this, fired, frame](const hal::I2cMessage&) {
                        if (*fired || framesDelivered_ + 1 < frame)
                            return I2cFault::none;
                        *fired = true;
                        return I2cFault::stuck_sda;
                    });
                    !added)
                    return added;
        // Nine SCL pulses through the recovery line release it.
        auto pulses = std::make_shared<int>(0);
        return gpio_.listen(line->chip, line->line, [bus, pulses](int level) {
            if (!bus->stuck()) {
                *pulses = 0;
                return;
            }
            if (level && ++*pulses >= 9) {
                *pulses = 0;
                bus->recoverBus();
            }
        });
    }
    case EmuFault::Kind::muxStuck: {
        const auto* mux = board().findMux(fault.target);
        auto* bus = mux ? emuI2c(mux->bus) : nullptr;
        if (!bus)
            return fail(Errc::not_found, "fault " + fault.spec + ": switch " + fault.target + " is not emulated");
        return addFaultHook(bus->root(), mux->address, [](const hal::I2cMessage&) { return I2cFault::stuck_sda; });
    }
    case EmuFault::Kind::hwSet: {
        auto* model = ipModel(instance); // checkFault() above refused co-simulated instances
        if (!model)
            return fail(Errc::not_found, "fault " + fault.spec + ": no model of " + instance);
        return model->hwSet(reg, fault.value);
    }
    case EmuFault::Kind::stuckLow:
    case EmuFault::Kind::ignoreWrites: {
        const auto* where = design().findInstance(instance);
        const auto* r = where ? where->ip->findRegister(reg) : nullptr;
        auto* inner = baseWindow(instance);
        if (!r || !inner)
            return fail(Errc::not_found, "fault " + fault.spec + ": no window of " + instance);
        auto& wrapped = faultyWindows_[instance];
        if (!wrapped)
            wrapped = std::make_unique<FaultyWindow>(*inner);
        auto& faulty = static_cast<FaultyWindow&>(*wrapped);
        if (fault.kind == EmuFault::Kind::stuckLow)
            faulty.stickLow(r->offset, fault.value);
        else
            faulty.ignoreWrites(r->offset);
        return ok();
    }
    case EmuFault::Kind::lutCrc:
    case EmuFault::Kind::frameTimeout:
        return ok(); // played in deliverFrame()
    }
    return ok();
}

Status EmuHead::attachOptics()
{
    auto rig = calib::loadRig(board().rig, calib::RigFormat::camhead);
    if (!rig)
        return fail(rig.error());
    if (!options_.truthRig.empty()) {
        auto truth = calib::loadRig(options_.truthRig, calib::RigFormat::camhead);
        if (!truth)
            return fail(truth.error());
        if (auto s = calib::checkTruthRig(*rig, *truth, options_.truthRig.string()); !s)
            return s;
        rig = std::move(truth);
    }
    for (const auto& slot : board().sensors) {
        if (slot.slot >= int(rig->cameras.size()))
            return fail(Errc::mismatch, "camera slot " + std::to_string(slot.slot) +
                                            " has no camera in rig " + board().rig.string() +
                                            " (" + std::to_string(rig->cameras.size()) +
                                            " cameras)");
        if (slot.capture.backend != board::CaptureDesc::Backend::fpga) {
            if (auto s = buildKernelCamera(slot, rig->cameras[std::size_t(slot.slot)]); !s)
                return s;
            continue;
        }
        auto physics = options_.physics;
        physics.seed = options_.physics.seed * 1000 + std::uint64_t(slot.slot);
        auto optics = std::make_shared<CalibratedOptics>(rig->cameras[std::size_t(slot.slot)]);
        if (auto cmv = cmvSensors_.find(slot.slot); cmv != cmvSensors_.end()) {
            cmv->second->setOptics(std::move(optics));
            cmv->second->setScene(options_.scene);
            cmv->second->setPhysics(physics);
            cmv->second->setBayer(options_.bayer);
            continue;
        }
        auto& sensor = *sensors_.at(slot.slot);
        sensor.setOptics(std::move(optics));
        sensor.setScene(options_.scene);
        sensor.setPhysics(physics);
        sensor.setBayer(options_.bayer);
    }
    scheduleFrame();
    return ok();
}

// A v4l2 slot's camera: an emulated video node and sensor sub-device with the
// IMX219's controls, rendering the scene through the slot's rig camera with
// the same renderer (and noise seed) as a PL-received IMX219. Its lines are
// 3448 pixels long like the imx219 driver's modes, so an exposure becomes
// the same number of lines on either path. libcamera slots are not emulated.
Status EmuHead::buildKernelCamera(const board::SensorSlot& slot, const calib::Camera& calibrated)
{
    if (slot.capture.backend != board::CaptureDesc::Backend::v4l2)
        return ok(); // bring-up reports what libcamera says
    for (const auto& f : options_.faults)
        if (f.kind == EmuFault::Kind::sensorNack && f.camera == slot.slot)
            return ok(); // the driver did not bind: no nodes
    auto controls = capture::SensorControlModel::forPart(slot.capture.controls.empty() ? slot.part : slot.capture.controls);
    if (!controls)
        return fail(controls.error().context("camera slot " + std::to_string(slot.slot)));
    constexpr int lineLength = 3448;
    if (calibrated.width >= lineLength)
        return fail(Errc::unsupported, "camera slot " + std::to_string(slot.slot) + ": emulated v4l2 camera of " +
                                           std::to_string(calibrated.width) + " pixels per line exceeds the line length");
    capture::EmuCameraSpec spec;
    spec.video = slot.capture.video;
    spec.subdev = slot.capture.subdev;
    spec.sizes = {{calibrated.width, calibrated.height}};
    spec.hblank = lineLength - calibrated.width;
    spec.controls = *controls;
    auto renderer = std::make_shared<SensorRenderer>();
    auto optics = std::make_shared<CalibratedOptics>(calibrated);
    auto physics = options_.physics;
    physics.seed = options_.physics.seed * 1000 + std::uint64_t(slot.slot);
    spec.renderer = [renderer, optics, scene = options_.scene, physics](std::span<std::uint16_t> codes, int, int,
                                                                         double exposureUs, double gain,
                                                                         std::uint64_t sequence) {
        renderer->prepare(*optics, scene.get(), true);
        const double relative = exposureUs / Imx219Model::referenceExposureUs;
        renderer->render(physics, sequence, [relative](int) { return relative; }, gain, nullptr, codes);
    };
    kernelCameras_[slot.slot] = &v4l2_.add(std::move(spec));
    return ok();
}

capture::EmuV4l2* EmuHead::emuCamera(int slot)
{
    auto it = kernelCameras_.find(slot);
    return it == kernelCameras_.end() ? nullptr : it->second;
}

void EmuHead::scheduleFrame()
{
    // The frame-sync generator: a trigger every FSYNC_PERIOD ticks while
    // enabled; polled every millisecond while disabled.
    auto* sys = ipModel("sysid");
    const std::uint32_t ctrl = *sys->peek("FSYNC_CTRL");
    const std::uint64_t hz = design().capability("axi_clock_hz").value_or(100'000'000);
    Nanos period = 1ms;
    if (sysid::FSYNC_CTRL::ENABLE::get(ctrl))
        period = Nanos(std::int64_t(*sys->peek("FSYNC_PERIOD")) * 1'000'000'000 / std::int64_t(hz));
    // A trigger closer than a sensor's frame time is missed (deliverFrame
    // says so), as on hardware; the events are never scheduled closer than
    // the shortest frame time of a streaming sensor (1 ms when none streams),
    // so no FSYNC_PERIOD, even a forced one of 1 tick, floods the clock.
    Nanos floor = Nanos::max();
    for (const auto& [slot, sensor] : sensors_)
        if (sensor->streaming() && sensor->powered())
            floor = std::min(floor, sensor->frameTime());
    for (const auto& [slot, sensor] : cmvSensors_)
        if (sensor->ready() && sensor->value<chips::cmv12000::Number_frames>() > 0)
            floor = std::min(floor, sensor->frameTime());
    if (floor == Nanos::max() || floor < Nanos(1ms) / 10)
        floor = floor == Nanos::max() ? Nanos(1ms) : Nanos(1ms) / 10;
    if (period < floor)
        period = floor;
    clock_.at(clock_.now() + period, [this] {
        deliverFrame();
        scheduleFrame();
    });
}

void EmuHead::deliverFrame()
{
    auto* sys = ipModel("sysid");
    if (!sysid::FSYNC_CTRL::ENABLE::get(*sys->peek("FSYNC_CTRL")))
        return;
    const std::uint64_t hz = design().capability("axi_clock_hz").value_or(100'000'000);
    const Nanos period(std::int64_t(*sys->peek("FSYNC_PERIOD")) * 1'000'000'000 / std::int64_t(hz));
    captureErrors_.clear();
    // Sensors render in parallel (each has its own seeded noise stream, so
    // the frames do not depend on the thread count); receivers then take them
    // in slot order.
    const auto& slots = board().sensors;
    std::vector<std::optional<Result<RawFrame>>> frames(slots.size());
    for (const auto& [slot, camera] : kernelCameras_) { // they run on their own; faults reach them here
        if (sensorDead(slot, framesDelivered_ + 1))
            camera->unplug();
        if (frameLost(slot, framesDelivered_ + 1))
            camera->stallNextPoll();
    }
    auto render = [&](std::size_t i) {
        if (auto cmv = cmvSensors_.find(slots[i].slot); cmv != cmvSensors_.end()) {
            // The frame sync's edge on FRAME_REQ takes Number_frames frames (none in standby).
            auto& sensor = *cmv->second;
            if (sensorDead(slots[i].slot, framesDelivered_ + 1))
                return;
            sensor.setFrameRequestPin(1);
            sensor.setFrameRequestPin(0);
            if (!sensor.streaming())
                return;
            if (sensor.frameTime() > period) {
                frames[i] = fail(Errc::timeout, sensor.modelName() + ": frame time " +
                                                    std::to_string(sensor.frameTime().count() / 1000) +
                                                    " us exceeds the frame-sync period " +
                                                    std::to_string(period.count() / 1000) + " us; trigger missed");
                return;
            }
            frames[i] = sensor.captureFrame();
            return;
        }
        if (!sensors_.count(slots[i].slot))
            return; // kernel-driven
        auto& sensor = *sensors_.at(slots[i].slot);
        if (!sensor.streaming() || !sensor.powered() || sensorDead(slots[i].slot, framesDelivered_ + 1))
            return;
        if (sensor.frameTime() > period) {
            frames[i] = fail(Errc::timeout,
                             sensor.modelName() + ": frame time " +
                                 std::to_string(sensor.frameTime().count() / 1000) +
                                 " us exceeds the frame-sync period " +
                                 std::to_string(period.count() / 1000) + " us; trigger missed");
            return;
        }
        frames[i] = sensor.captureFrame();
    };
    const std::size_t threads = std::max<std::size_t>(1, std::min<std::size_t>(std::thread::hardware_concurrency(), slots.size()));
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            for (std::size_t i = t; i < slots.size(); i += threads)
                render(i);
        });
    for (auto& thread : pool)
        thread.join();
    for (std::size_t i = 0; i < slots.size(); ++i) {
        if (!frames[i])
            continue;
        if (!*frames[i]) {
            captureErrors_[slots[i].slot] = frames[i]->error().message();
            continue;
        }
        if (frameLost(slots[i].slot, framesDelivered_ + 1))
            continue; // the receiver never sees this frame (frame-timeout fault)
        if (auto status = receiveFrame(slots[i].receiver, **frames[i]); !status)
            captureErrors_[slots[i].slot] = status.error().message();
    }
    ++framesDelivered_;
    if (framesDelivered_ == 1)
        for (const auto& f : options_.faults)
            if (auto* window = f.kind == EmuFault::Kind::lutCrc ? baseWindow("stitcher") : nullptr) {
                // One bit of the uploaded LUT flips in DDR: the stitcher's CRC check catches it.
                // The LUT's place is read through the window (a model's or simulated RTL's).
                namespace st = regs::panohead::stitcher;
                auto hi = window->read32(st::LUT_ADDR_HI::offset);
                auto lo = window->read32(st::LUT_ADDR_LO::offset);
                auto size = window->read32(st::LUT_SIZE::offset);
                if (hi && lo && size && *size > 0)
                    if (auto bytes = memory_->map((std::uint64_t(*hi) << 32 | *lo) + *size - 1, 1); bytes)
                        (*bytes)[0] ^= 0x01;
            }
    (void)sys->hwSet("FSYNC_COUNT", *sys->peek("FSYNC_COUNT") + 1);
    (void)sys->hwSet("IRQ_STATUS", *sys->peek("IRQ_STATUS") | sysid::IRQ_STATUS::FRAME_SYNC::mask);
    const bool line = sysid::CTRL::IRQ_ENABLE::get(*sys->peek("CTRL")) &&
                      (*sys->peek("IRQ_STATUS") & *sys->peek("IRQ_MASK")) != 0;
    if (line)
        if (auto it = irqs_.find("sysid"); it != irqs_.end())
            it->second->raise();
}

// A sensor frame into its receiver: the model's, or the simulated core's stream input.
Status EmuHead::receiveFrame(const std::string& receiver, const RawFrame& frame)
{
    if (auto* core = cosimCore(receiver))
        return core->receive(frame);
    return receivers_.at(receiver)->receive(frame);
}

hal::rtl::CosimCore* EmuHead::cosimCore(const std::string& instance)
{
    auto it = cosimCores_.find(instance);
    return it == cosimCores_.end() ? nullptr : it->second.get();
}

// The instance's window before any fault wraps it.
hal::MmioWindow* EmuHead::baseWindow(const std::string& instance)
{
    if (auto* core = cosimCore(instance))
        return &core->window();
    auto it = windows_.find(instance);
    return it == windows_.end() ? nullptr : it->second.get();
}

CamrxModel* EmuHead::receiverModel(const std::string& instance)
{
    auto it = receivers_.find(instance);
    return it == receivers_.end() ? nullptr : it->second;
}

Result<hal::MmioWindow*> EmuHead::window(const std::string& instance)
{
    if (auto faulty = faultyWindows_.find(instance); faulty != faultyWindows_.end())
        return faulty->second.get();
    if (auto* window = baseWindow(instance))
        return window;
    return fail(Errc::not_found, "design " + std::string(design().name) +
                                     " has no IP instance \"" + instance + "\"");
}

Result<hal::EventSource*> EmuHead::irq(const std::string& instance)
{
    auto it = irqs_.find(instance);
    if (it == irqs_.end())
        return fail(Errc::not_found, "IP instance \"" + instance + "\" has no interrupt");
    return it->second.get();
}

Result<hal::I2cBus*> EmuHead::i2c(const std::string& bus)
{
    auto it = i2cBuses_.find(bus);
    if (it == i2cBuses_.end())
        return fail(Errc::not_found, "board " + board().name + " has no I2C bus \"" + bus + "\"");
    return it->second.get();
}

Result<hal::SpiDevice*> EmuHead::spi(const std::string& device)
{
    if (auto* found = emuSpi(device))
        return found;
    return fail(Errc::not_found, "board " + board().name + " has no SPI device \"" + device + "\"");
}

EmuI2cBus* EmuHead::emuI2c(const std::string& bus)
{
    auto it = i2cBuses_.find(bus);
    return it == i2cBuses_.end() ? nullptr : it->second.get();
}

RegisterFileModel* EmuHead::ipModel(const std::string& instance)
{
    auto it = ipModels_.find(instance);
    return it == ipModels_.end() ? nullptr : it->second.get();
}

std::uint64_t EmuHead::framesShown() const { return hdmiSink_ ? hdmiSink_->framesShown() : 0; }

std::optional<HdmiFrame> EmuHead::lastFrame() const
{
    if (!hdmiSink_ || hdmiSink_->frames().empty())
        return std::nullopt;
    const auto& received = hdmiSink_->frames().back();
    return HdmiFrame{received.pixels.width, received.pixels.height, received.pixels.format, received.pixels.bytes,
                     received.timing.hActive, received.timing.vActive, received.timing.describe()};
}

std::string EmuHead::lastBlankReason() const { return hdmiSink_ ? hdmiSink_->lastBlankReason() : std::string(); }

void EmuHead::unplugMonitor()
{
    if (hdmi_)
        hdmi_->monitor().unplug();
}

void EmuHead::plugMonitor(std::vector<std::uint8_t> edid)
{
    if (hdmi_)
        hdmi_->monitor().plug(std::move(edid));
}

Result<std::span<std::uint8_t>> EmuHead::mapMemory(std::uint64_t busAddress, std::size_t length)
{
    return memory_->map(busAddress, length);
}

std::optional<I2cBusReport> EmuHead::i2cReport(const std::string& name)
{
    auto* bus = emuI2c(name);
    if (!bus)
        return std::nullopt;
    I2cBusReport report{name, bus->transferCount(), bus->bitCount(), bus->busyTime(), {}};
    std::vector<I2cSegment::Entry> devices;
    bus->root().listDevices(devices);
    for (auto& device : devices)
        report.devices.push_back({std::move(device.segment), device.address, std::move(device.model)});
    return report;
}

std::vector<GpioLevel> EmuHead::gpioLevels() const
{
    std::vector<GpioLevel> levels;
    for (auto& line : gpio_.lines())
        levels.push_back({std::move(line.chip), std::move(line.line), line.level, line.requested,
                          std::move(line.consumer)});
    return levels;
}

EmuSpiDevice* EmuHead::emuSpi(const std::string& device)
{
    auto it = spiDevices_.find(device);
    return it == spiDevices_.end() ? nullptr : it->second.get();
}

Cmv12000Model* EmuHead::cmv12000Model(int slot)
{
    auto it = cmvSensors_.find(slot);
    return it == cmvSensors_.end() ? nullptr : it->second.get();
}

Imx219Model* EmuHead::sensorModel(int slot)
{
    auto it = sensors_.find(slot);
    return it == sensors_.end() ? nullptr : it->second.get();
}

} // namespace camhead::platform
