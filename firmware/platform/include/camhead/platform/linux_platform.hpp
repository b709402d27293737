// The platform of a real board: UIO or /dev/mem windows, i2c-dev, spidev, libgpiod, u-dma-buf.
#pragma once

#include "camhead/platform/platform.hpp"

#include <map>

namespace camhead::platform {

class LinuxPlatform final : public Platform {
public:
    // Opens every device the board names; the first that fails is reported
    // with the board name and what was being opened.
    static Result<std::unique_ptr<LinuxPlatform>> open(const board::Board& board);

    bool emulated() const override { return false; }
    Result<hal::MmioWindow*> window(const std::string& instance) override;
    Result<hal::EventSource*> irq(const std::string& instance) override;
    Result<hal::I2cBus*> i2c(const std::string& bus) override;
    Result<hal::SpiDevice*> spi(const std::string& device) override;
    hal::GpioProvider& gpio() override { return *gpio_; }
    hal::DmaAllocator& dma() override { return *dma_; }
    hal::Clock& clock() override { return clock_; }
    capture::V4l2Io& v4l2() override { return *v4l2_; }

private:
    LinuxPlatform(board::Board board, const regs::Design& design);
    Status openAll();
    Status openWindows();

    hal::SystemClock clock_;
    std::unique_ptr<hal::GpioProvider> gpio_;
    std::unique_ptr<hal::DmaAllocator> dma_;
    std::unique_ptr<capture::V4l2Io> v4l2_ = capture::makeLinuxV4l2Io();
    std::map<std::string, std::unique_ptr<hal::MmioWindow>> windows_;
    std::map<std::string, std::unique_ptr<hal::EventSource>> irqs_;
    std::map<std::string, std::unique_ptr<hal::I2cBus>> i2cBuses_;
    std::map<std::string, std::unique_ptr<hal::SpiDevice>> spiDevices_;
};

} // namespace camhead::platform
