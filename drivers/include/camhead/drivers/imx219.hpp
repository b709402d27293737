// Driver of the Sony IMX219 (I2C): power sequencing and identification.
#pragma once

#include "camhead/drivers/pca9548.hpp"
#include "camhead/hal/clock.hpp"
#include "camhead/hal/gpio.hpp"
#include "camhead/hal/i2c.hpp"

namespace camhead::drivers {

// Where a sensor sits: its bus, an optional switch channel, its pins.
struct Imx219Wiring {
    hal::I2cBus* bus = nullptr;
    std::uint8_t address = 0x10;
    Pca9548* mux = nullptr;
    unsigned muxChannel = 0;
    hal::GpioLine* power = nullptr; // supply enable, active high; null: always on
    hal::GpioLine* xclr = nullptr;  // XCLR (reset, low = held in reset); null: tied high
};

class Imx219 {
public:
    static constexpr std::uint16_t regChipId = 0x0000;
    static constexpr std::uint16_t chipId = 0x0219;

    Imx219(const Imx219Wiring& wiring, hal::Clock& clock) : wiring_(wiring), clock_(clock) {}

    // Datasheet order: supplies on, settle, XCLR released, 6.2 ms start-up.
    Status powerUp();
    // XCLR low, then supplies off.
    Status powerDown();
    // Reads CHIP_ID; mismatch names the value found.
    Result<std::uint16_t> identify();

private:
    Status route();

    Imx219Wiring wiring_;
    hal::Clock& clock_;
};

} // namespace camhead::drivers
