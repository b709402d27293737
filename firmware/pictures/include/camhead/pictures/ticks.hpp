// Axis ticks at "nice" values (1, 2 or 5 times a power of ten) and their labels.
#pragma once

#include <string>
#include <vector>

namespace camhead::pictures {

// About `target` evenly spaced ticks covering [lo, hi] (only those inside it), step
// 1, 2 or 5 x 10^k. lo == hi gives that one value; non-finite bounds give none.
std::vector<double> linearTicks(double lo, double hi, int target = 6);

// Ticks of a logarithmic axis over [lo, hi] (both > 0): the powers of ten inside it,
// with 2 and 5 times them when it spans fewer than three decades; when no power of
// ten falls inside, the linear ticks of the range.
std::vector<double> logTicks(double lo, double hi);

// A tick label: as many decimals as the spacing to the neighbouring ticks needs (step
// 0.25 -> "0.25", step 5 -> "10"), no trailing zeros, "-0" shown as "0"; magnitudes
// of 10^7 and more (or below 10^-4, not zero) in exponent form ("1.5e+07").
std::string tickLabel(double value, double step);

} // namespace camhead::pictures
