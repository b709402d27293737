// emu-ring8 at a quarter of its sensor resolution for daemon tests that stream (seconds, not minutes).
#pragma once

#include "camheadd_run.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace camhead::test {

// emu-ring8 with its rig at a quarter of the resolution (8 x 410 x 308
// pixels per frame), the same geometry; returns the board file.
inline std::filesystem::path smallRing(const std::filesystem::path& dir)
{
    const std::filesystem::path source = CAMHEAD_SOURCE_DIR;
    nlohmann::json rig = readJson(source / "bsp/rigs/ring8-imx219.json");
    for (auto& camera : rig["cameras"]) {
        camera["resolution"] = {camera["resolution"][0].get<int>() / 4, camera["resolution"][1].get<int>() / 4};
        for (const char* f : {"fx", "fy"})
            camera[f] = camera[f].get<double>() / 4;
        for (const char* c : {"cx", "cy"})
            camera[c] = (camera[c].get<double>() + 0.5) / 4 - 0.5;
    }
    std::ofstream(dir / "rig.json") << rig.dump(2);
    nlohmann::json board = readJson(source / "bsp/emu-ring8/board.json");
    board["rig"] = "rig.json";
    if (board.contains("hdmi") && board["hdmi"].contains("emu_monitor_edid"))
        board["hdmi"]["emu_monitor_edid"] = (source / "bsp/emu-ring8" / board["hdmi"]["emu_monitor_edid"].get<std::string>())
                                                .lexically_normal()
                                                .string(); // other files the board names stay where they are
    std::ofstream(dir / "board.json") << board.dump(2);
    return dir / "board.json";
}

} // namespace camhead::test
