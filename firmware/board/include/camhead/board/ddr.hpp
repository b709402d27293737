// The DDR memories a board's PL can be wired to, by name: their peak bandwidth is what the
// DDR budget (camhead/budget) and the RTL co-simulation's memory model measure against.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace camhead::board {

struct DdrPreset {
    std::string_view name;        // "ddr3-1066-x32", the board file's memory.ddr
    std::string_view description; // "ZedBoard: DDR3-1066, 32-bit"
    double transfersPerSecond;    // MT/s x 1e6
    int busBits;                  // data bus width
    // Peak bytes per second: transfers per second times the bus width in bytes.
    double peakBytesPerSecond() const { return transfersPerSecond * busBits / 8; }
};

std::span<const DdrPreset> ddrPresets();
const DdrPreset* findDdrPreset(std::string_view name);
// "ddr3-1066-x32, ddr4-2400-x64" for error messages.
std::string ddrPresetNames();

} // namespace camhead::board
