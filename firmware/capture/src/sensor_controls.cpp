// Sensor control models: gain codes and control delays per part.
#include "camhead/capture/sensor_controls.hpp"

#include <charconv>
#include <cmath>

namespace camhead::capture {

Result<SensorControlModel> SensorControlModel::forPart(const std::string& part)
{
    SensorControlModel model;
    if (part == "imx219") {
        // Delays as libcamera's IMX219 helper has them: exposure 2, gain 1.
        model.gain = Gain::imx219;
        model.exposureDelay = 2;
        model.gainDelay = 1;
        return model;
    }
    constexpr std::string_view prefix = "linear:";
    if (part.starts_with(prefix)) {
        const char* first = part.data() + prefix.size();
        const char* last = part.data() + part.size();
        double unity = 0;
        const auto [end, ec] = std::from_chars(first, last, unity);
        if (ec != std::errc() || end != last || !(unity > 0) || !std::isfinite(unity))
            return fail(Errc::invalid_argument, "sensor control model \"" + part +
                                                    "\": the gain-1.0 code after \"linear:\" must be a positive number");
        model.gain = Gain::linear;
        model.linearUnity = unity;
        return model;
    }
    return fail(Errc::not_found, "no sensor control model for part \"" + part +
                                     "\" (known: imx219, linear:UNITY)");
}

double SensorControlModel::gainOfCode(double code) const
{
    if (gain == Gain::imx219)
        return 256.0 / (256.0 - code);
    return code / linearUnity;
}

double SensorControlModel::codeOfGain(double value) const
{
    if (gain == Gain::imx219)
        return 256.0 - 256.0 / value;
    return value * linearUnity;
}

} // namespace camhead::capture
