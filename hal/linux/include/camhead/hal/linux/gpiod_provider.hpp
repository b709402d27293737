// GPIO lines by chip and line name through libgpiod 1.6.
#pragma once

#include "camhead/hal/gpio.hpp"

#include <memory>

namespace camhead::hal::linux {

class GpiodProvider final : public GpioProvider {
public:
    // request.chip: a chip name ("gpiochip0"), number, path or label, as
    // gpiod_chip_open_lookup takes it; empty searches every chip for the line
    // name (gpiod_line_find: the first line of that name wins).
    // Errors: not_found (no such chip or line), busy (already requested), io.
    Result<std::unique_ptr<GpioLine>> request(const GpioRequest& request) override;
};

} // namespace camhead::hal::linux
