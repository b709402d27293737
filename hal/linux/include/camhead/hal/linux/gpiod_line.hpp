// A GPIO line requested through libgpiod 1.6, released when destroyed.
#pragma once

#include "camhead/hal/gpio.hpp"

#include <string>

struct gpiod_chip;
struct gpiod_line;

namespace camhead::hal::linux {

// Made by GpiodProvider. Values are logical: libgpiod applies active-low.
class GpiodLine final : public GpioLine {
public:
    // Takes ownership of `chip` (closed in the destructor) and of the request
    // on `line`, which belongs to `chip` (released in the destructor).
    GpiodLine(std::string name, GpioDirection direction, bool activeLow, gpiod_chip* chip,
              gpiod_line* line);
    ~GpiodLine() override;

    GpiodLine(const GpiodLine&) = delete;
    GpiodLine& operator=(const GpiodLine&) = delete;

private:
    Result<int> doGet() override;
    Status doSet(int value) override;

    gpiod_chip* chip_;
    gpiod_line* line_;
};

} // namespace camhead::hal::linux
