// Nice tick values and their labels.
#include "camhead/pictures/ticks.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>

namespace camhead::pictures {

namespace {

// A step of mantissa x 10^exponent, mantissa 1, 2 or 5.
struct Step {
    double mantissa;
    int exponent;
    double value() const { return exponent < 0 ? mantissa / std::pow(10.0, -exponent) : mantissa * std::pow(10.0, exponent); }
    // k steps, computed so that decimal ticks are the nearest doubles (-3 x 0.1 is -0.3).
    double times(double k) const
    {
        return exponent < 0 ? k * mantissa / std::pow(10.0, -exponent) : k * mantissa * std::pow(10.0, exponent);
    }
};

Step niceStep(double span, int target)
{
    const double raw = span / std::max(target, 1);
    int exponent = int(std::floor(std::log10(raw)));
    const double f = raw / std::pow(10.0, exponent);
    double mantissa = f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10;
    if (mantissa == 10)
        mantissa = 1, ++exponent;
    return {mantissa, exponent};
}

} // namespace

std::vector<double> linearTicks(double lo, double hi, int target)
{
    if (!std::isfinite(lo) || !std::isfinite(hi))
        return {};
    if (lo > hi)
        std::swap(lo, hi);
    if (lo == hi)
        return {lo};
    const Step step = niceStep(hi - lo, target);
    std::vector<double> ticks;
    const double slack = step.value() * 1e-9;
    for (double k = std::ceil((lo - slack) / step.value()); step.times(k) <= hi + slack && ticks.size() < 1000; k += 1)
        ticks.push_back(k == 0 ? 0.0 : step.times(k));
    return ticks;
}

std::vector<double> logTicks(double lo, double hi)
{
    if (!(lo > 0) || !(hi > 0) || !std::isfinite(lo) || !std::isfinite(hi))
        return {};
    if (lo > hi)
        std::swap(lo, hi);
    const double decades = std::log10(hi / lo);
    std::vector<double> ticks;
    for (double e = std::floor(std::log10(lo)); e <= std::ceil(std::log10(hi)); e += 1) {
        const double power = std::pow(10.0, e);
        for (double m : {1.0, 2.0, 5.0}) {
            if (m != 1.0 && decades >= 3)
                continue;
            const double v = m * power;
            if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9))
                ticks.push_back(v);
        }
    }
    if (ticks.size() < 2)
        return linearTicks(lo, hi, 5);
    return ticks;
}

std::string tickLabel(double value, double step)
{
    if (!std::isfinite(value))
        return "?";
    char text[64];
    const double magnitude = std::abs(value);
    if (magnitude >= 1e7 || (magnitude > 0 && magnitude < 1e-4)) {
        std::snprintf(text, sizeof text, "%.2g", value);
        return text;
    }
    step = std::abs(step);
    int decimals = 0;
    if (step > 0 && std::isfinite(step))
        decimals = std::clamp(int(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
    // A step of 0.25 needs two decimals although log10 says one.
    while (decimals < 6 && step > 0 &&
           std::abs(std::round(step * std::pow(10.0, decimals)) - step * std::pow(10.0, decimals)) > 1e-6)
        ++decimals;
    const int written = std::snprintf(text, sizeof text, "%.*f", decimals, value);
    // Trailing zeros (and the point) trimmed on the buffer: g++ 12 with ASan at -O2 raises a
    // false -Wrestrict inside std::string's pop_back/assign here.
    std::size_t length = written > 0 ? std::min(std::size_t(written), sizeof text - 1) : 0;
    if (std::memchr(text, '.', length)) {
        while (length > 0 && text[length - 1] == '0')
            --length;
        if (length > 0 && text[length - 1] == '.')
            --length;
    }
    if (length == 2 && text[0] == '-' && text[1] == '0') { // "-0"
        text[0] = '0';
        length = 1;
    }
    return std::string(text, length);
}

} // namespace camhead::pictures
