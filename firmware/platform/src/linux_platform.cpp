// Opening a real board's devices through the Linux backends.
#include "camhead/platform/linux_platform.hpp"

#include "camhead/hal/linux/dev_mem_window.hpp"
#include "camhead/hal/linux/gpiod_provider.hpp"
#include "camhead/hal/linux/i2c_dev_bus.hpp"
#include "camhead/hal/linux/spi_dev_device.hpp"
#include "camhead/hal/linux/udmabuf_allocator.hpp"
#include "camhead/hal/linux/uio_device.hpp"

namespace camhead::platform {

namespace lx = hal::linux;

LinuxPlatform::LinuxPlatform(board::Board board, const regs::Design& design)
    : Platform(std::move(board), design)
{
}

Result<std::unique_ptr<LinuxPlatform>> LinuxPlatform::open(const board::Board& board)
{
    const regs::Design* design = regs::findDesign(board.design);
    if (!design)
        return fail(Errc::not_found, board.name + ": unknown PL design " + board.design);
    std::unique_ptr<LinuxPlatform> platform(new LinuxPlatform(board, *design));
    if (auto status = platform->openAll(); !status)
        return fail(Error(status.error()).context(board.name));
    return platform;
}

Status LinuxPlatform::openWindows()
{
    for (const auto& desc : board().ipWindows) {
        const auto* instance = design().findInstance(desc.instance);
        if (!desc.uio.empty()) {
            auto device = lx::UioDevice::open(desc.uio);
            if (!device)
                return fail(device.error());
            auto window = (*device)->mapWindow();
            if (!window)
                return fail(window.error());
            if ((*window)->size() < instance->size)
                return fail(Errc::mismatch, desc.instance + ": UIO map of " + desc.uio + " is " +
                                                hex((*window)->size()) + " bytes, the design needs " +
                                                hex(instance->size));
            if (instance->irq >= 0) {
                auto event = (*device)->openEvent();
                if (!event)
                    return fail(event.error());
                irqs_[desc.instance] = std::move(*event);
            }
            windows_[desc.instance] = std::move(*window);
        } else {
            auto window = lx::DevMemWindow::open(desc.instance, *desc.phys, instance->size);
            if (!window)
                return fail(window.error());
            windows_[desc.instance] = std::move(*window);
        }
    }
    return ok();
}

Status LinuxPlatform::openAll()
{
    if (auto status = openWindows(); !status)
        return status;
    for (const auto& bus : board().i2cBuses) {
        auto opened = lx::I2cDevBus::open(bus.device);
        if (!opened)
            return fail(opened.error());
        i2cBuses_[bus.name] = std::move(*opened);
    }
    for (const auto& spi : board().spiDevices) {
        auto opened = lx::SpiDevDevice::open(spi.device, {spi.mode, spi.speedHz, spi.bitsPerWord});
        if (!opened)
            return fail(opened.error());
        spiDevices_[spi.name] = std::move(*opened);
    }
    gpio_ = std::make_unique<lx::GpiodProvider>();
    auto dma = lx::UdmabufAllocator::open(board().memory.udmabuf);
    if (!dma)
        return fail(dma.error());
    dma_ = std::move(*dma);
    return ok();
}

Result<hal::MmioWindow*> LinuxPlatform::window(const std::string& instance)
{
    auto it = windows_.find(instance);
    if (it == windows_.end())
        return fail(Errc::not_found, "board " + board().name + " maps no window for \"" +
                                         instance + "\"");
    return it->second.get();
}

Result<hal::EventSource*> LinuxPlatform::irq(const std::string& instance)
{
    auto it = irqs_.find(instance);
    if (it == irqs_.end())
        return fail(Errc::not_found, "IP instance \"" + instance + "\" has no interrupt");
    return it->second.get();
}

Result<hal::I2cBus*> LinuxPlatform::i2c(const std::string& bus)
{
    auto it = i2cBuses_.find(bus);
    if (it == i2cBuses_.end())
        return fail(Errc::not_found, "board " + board().name + " has no I2C bus \"" + bus + "\"");
    return it->second.get();
}

Result<hal::SpiDevice*> LinuxPlatform::spi(const std::string& device)
{
    auto it = spiDevices_.find(device);
    if (it == spiDevices_.end())
        return fail(Errc::not_found,
                    "board " + board().name + " has no SPI device \"" + device + "\"");
    return it->second.get();
}

} // namespace camhead::platform
