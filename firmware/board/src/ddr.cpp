// DDR presets: the memories of the boards camhead supports (peak = MT/s x bus bytes).
#include "camhead/board/ddr.hpp"

#include <array>

namespace camhead::board {

namespace {

constexpr std::array presets{
    DdrPreset{"ddr3-1066-x32", "ZedBoard (Zynq-7020 PS DDR controller): DDR3-1066, 32-bit", 1066.67e6, 32},
    DdrPreset{"ddr4-2400-x64", "ZCU104 (Zynq UltraScale+ PS DDR controller): DDR4-2400, 64-bit", 2400e6, 64},
};

} // namespace

std::span<const DdrPreset> ddrPresets() { return presets; }

const DdrPreset* findDdrPreset(std::string_view name)
{
    for (const auto& preset : presets)
        if (preset.name == name)
            return &preset;
    return nullptr;
}

std::string ddrPresetNames()
{
    std::string names;
    for (const auto& preset : presets)
        names += (names.empty() ? "" : ", ") + std::string(preset.name);
    return names;
}

} // namespace camhead::board
