// GPIO line values through libgpiod 1.6.
#include "camhead/hal/linux/gpiod_line.hpp"

#include "os_error.hpp"

#include <cerrno>
#include <gpiod.h>

namespace camhead::hal::linux {

GpiodLine::GpiodLine(std::string name, GpioDirection direction, bool activeLow, gpiod_chip* chip,
                     gpiod_line* line)
    : GpioLine(std::move(name), direction, activeLow), chip_(chip), line_(line)
{
}

GpiodLine::~GpiodLine()
{
    gpiod_line_release(line_);
    gpiod_chip_close(chip_);
}

Result<int> GpiodLine::doGet()
{
    const int value = gpiod_line_get_value(line_);
    if (value < 0)
        return fail(osError(name() + ": get value", errno));
    return value;
}

Status GpiodLine::doSet(int value)
{
    if (gpiod_line_set_value(line_, value) < 0)
        return fail(osError(name() + ": set value " + std::to_string(value), errno));
    return ok();
}

} // namespace camhead::hal::linux
