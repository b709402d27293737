// emu-ring8 boards at a quarter of their sensor resolution for daemon tests that stream (seconds, not minutes).
#pragma once

#include "camheadd_run.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace camhead::test {

// The ring8 rig at a quarter of its resolution (the same geometry), written as DIR/rig.json.
inline std::filesystem::path writeQuarterRig(const std::filesystem::path& dir)
{
    nlohmann::json rig = readJson(std::filesystem::path(CAMHEAD_SOURCE_DIR) / "bsp/rigs/ring8-imx219.json");
    for (auto& camera : rig["cameras"]) {
        camera["resolution"] = {camera["resolution"][0].get<int>() / 4, camera["resolution"][1].get<int>() / 4};
        for (const char* f : {"fx", "fy"})
            camera[f] = camera[f].get<double>() / 4;
        for (const char* c : {"cx", "cy"})
            camera[c] = (camera[c].get<double>() + 0.5) / 4 - 0.5;
    }
    std::ofstream(dir / "rig.json") << rig.dump(2);
    return dir / "rig.json";
}

// bsp/NAME/board.json with the ring8 rig at a quarter of the resolution (8 x 410 x 308
// pixels to render per frame instead of 8 x 1640 x 1232, the same geometry), written
// as DIR/NAME.json next to DIR/rig.json; `edit` changes the board before it is written.
// Other files the board names stay where they are.
inline std::filesystem::path smallBoard(const std::filesystem::path& dir, const std::string& name = "emu-ring8",
                                        const std::function<void(nlohmann::json&)>& edit = {})
{
    const std::filesystem::path source = CAMHEAD_SOURCE_DIR;
    writeQuarterRig(dir);
    nlohmann::json board = readJson(source / "bsp" / name / "board.json");
    board["rig"] = "rig.json";
    if (board.contains("hdmi") && board["hdmi"].contains("emu_monitor_edid"))
        board["hdmi"]["emu_monitor_edid"] =
            (source / "bsp" / name / board["hdmi"]["emu_monitor_edid"].get<std::string>()).lexically_normal().string();
    if (edit)
        edit(board);
    const auto file = dir / (name + ".json");
    std::ofstream(file) << board.dump(2);
    return file;
}

inline std::filesystem::path smallRing(const std::filesystem::path& dir) { return smallBoard(dir); }

} // namespace camhead::test
