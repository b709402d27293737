// Direction checks on top of the GPIO hooks.
#include "camhead/hal/gpio.hpp"

namespace camhead::hal {

Result<int> GpioLine::get() { return doGet(); }

Status GpioLine::set(int value)
{
    if (direction_ != GpioDirection::output)
        return fail(Errc::invalid_argument, name_ + ": cannot set an input line");
    if (value != 0 && value != 1)
        return fail(Errc::invalid_argument,
                    name_ + ": value " + std::to_string(value) + " is not 0 or 1");
    return doSet(value);
}

} // namespace camhead::hal
