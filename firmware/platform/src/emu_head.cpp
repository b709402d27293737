// Wiring of the emulated head from a board description.
#include "camhead/platform/emu_head.hpp"

namespace camhead::platform {

using namespace hal::emu;

EmuHead::EmuHead(board::Board board, const regs::Design& design)
    : Platform(std::move(board), design)
{
}

Result<std::unique_ptr<EmuHead>> EmuHead::create(const board::Board& board)
{
    const regs::Design* design = regs::findDesign(board.design);
    if (!design)
        return fail(Errc::not_found, board.name + ": unknown PL design " + board.design);
    std::unique_ptr<EmuHead> head(new EmuHead(board, *design));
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
    return buildSensors();
}

Status EmuHead::buildIpCores()
{
    for (const auto& instance : design().instances) {
        const std::string name(instance.name);
        auto model = std::make_unique<RegisterFileModel>(name, *instance.ip);
        // The bitstream the emulated board "loads" is the one its manifest names.
        if (instance.ip->name == "sysid") {
            if (auto s = model->hwSet("DESIGN_ID", design().id); !s)
                return s;
            if (auto s = model->hwSet("VERSION", design().version); !s)
                return s;
        }
        windows_[name] = std::make_unique<EmuMmioWindow>(name, instance.size, instance.base, *model);
        if (instance.irq >= 0)
            irqs_[name] = std::make_unique<EmuEvent>(name, clock_);
        ipModels_[name] = std::move(model);
    }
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
