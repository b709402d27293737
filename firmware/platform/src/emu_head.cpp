// Wiring of the emulated head from a board description.
#include "camhead/platform/emu_head.hpp"

#include "camhead/calib/rig_import.hpp"
#include "camhead/platform/calibrated_optics.hpp"
#include "camhead/regs/panohead/sysid.hpp"

#include <optional>
#include <thread>

namespace camhead::platform {

using namespace hal::emu;
using namespace std::chrono_literals;
using hal::Nanos;
namespace sysid = regs::panohead::sysid;

EmuHead::EmuHead(board::Board board, const regs::Design& design, EmuOptions options)
    : Platform(std::move(board), design), options_(std::move(options))
{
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
    return attachOptics();
}

Status EmuHead::buildIpCores()
{
    for (const auto& instance : design().instances) {
        const std::string name(instance.name);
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

Status EmuHead::attachOptics()
{
    auto rig = calib::loadRig(board().rig, calib::RigFormat::camhead);
    if (!rig)
        return fail(rig.error());
    for (const auto& slot : board().sensors) {
        if (slot.slot >= int(rig->cameras.size()))
            return fail(Errc::mismatch, "camera slot " + std::to_string(slot.slot) +
                                            " has no camera in rig " + board().rig.string() +
                                            " (" + std::to_string(rig->cameras.size()) +
                                            " cameras)");
        auto& sensor = *sensors_.at(slot.slot);
        sensor.setOptics(std::make_shared<CalibratedOptics>(rig->cameras[std::size_t(slot.slot)]));
        sensor.setScene(options_.scene);
        auto physics = options_.physics;
        physics.seed = options_.physics.seed * 1000 + std::uint64_t(slot.slot);
        sensor.setPhysics(physics);
        sensor.setBayer(options_.bayer);
    }
    scheduleFrame();
    return ok();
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
    if (period <= Nanos::zero())
        period = 1ms;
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
    auto render = [&](std::size_t i) {
        auto& sensor = *sensors_.at(slots[i].slot);
        if (!sensor.streaming() || !sensor.powered())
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
        if (auto status = receivers_.at(slots[i].receiver)->receive(**frames[i]); !status)
            captureErrors_[slots[i].slot] = status.error().message();
    }
    ++framesDelivered_;
    (void)sys->hwSet("FSYNC_COUNT", *sys->peek("FSYNC_COUNT") + 1);
    (void)sys->hwSet("IRQ_STATUS", *sys->peek("IRQ_STATUS") | sysid::IRQ_STATUS::FRAME_SYNC::mask);
    const bool line = sysid::CTRL::IRQ_ENABLE::get(*sys->peek("CTRL")) &&
                      (*sys->peek("IRQ_STATUS") & *sys->peek("IRQ_MASK")) != 0;
    if (line)
        if (auto it = irqs_.find("sysid"); it != irqs_.end())
            it->second->raise();
}

CamrxModel* EmuHead::receiverModel(const std::string& instance)
{
    auto it = receivers_.find(instance);
    return it == receivers_.end() ? nullptr : it->second;
}

Result<hal::MmioWindow*> EmuHead::window(const std::string& instance)
{
    auto it = windows_.find(instance);
    if (it == windows_.end())
        return fail(Errc::not_found, "design " + std::string(design().name) +
                                         " has no IP instance \"" + instance + "\"");
    return it->second.get();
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

Imx219Model* EmuHead::sensorModel(int slot)
{
    auto it = sensors_.find(slot);
    return it == sensors_.end() ? nullptr : it->second.get();
}

} // namespace camhead::platform
