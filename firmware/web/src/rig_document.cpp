// /api/rig (see rig_document.hpp).
#include "camhead/web/rig_document.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace camhead::web {

namespace {

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

const char* projectionName(lut::GridType type)
{
    switch (type) {
    case lut::GridType::equirect:
        return "equirectangular";
    case lut::GridType::cylinder:
        return "cylindrical";
    case lut::GridType::cpd:
        return "constant-pixel-density";
    default:
        return "rectilinear";
    }
}

// The smallest circular run of columns holding every used one: the complement of the
// longest circular run of unused columns.
nlohmann::json region(const std::vector<char>& columns, int y0, int y1)
{
    const int w = int(columns.size());
    int bestStart = 0, bestLength = 0;
    for (int start = 0; start < w; ++start) {
        if (columns[std::size_t(start)] || !columns[std::size_t((start + w - 1) % w)])
            continue; // a run of unused columns starts after a used one
        int length = 0;
        while (length < w && !columns[std::size_t((start + length) % w)])
            ++length;
        if (length > bestLength) {
            bestLength = length;
            bestStart = start;
        }
    }
    const int x0 = (bestStart + bestLength) % w, x1 = (bestStart + w - 1) % w;
    return {{"x0", bestLength ? x0 : 0}, {"x1", bestLength ? x1 : w - 1}, {"y0", y0}, {"y1", y1}};
}

} // namespace

nlohmann::json rigDocument(const calib::Rig& rig, const lut::Lut& lut)
{
    const auto& g = lut.grid;
    nlohmann::json doc;
    doc["panorama"] = {{"width", g.width},
                       {"height", g.height},
                       {"projection", projectionName(g.type)},
                       {"haov", degrees(g.lonMax - g.lonMin)},
                       {"vaov", degrees(g.latMax - g.latMin)},
                       {"vOffset", degrees(g.latMax + g.latMin) / 2}};
    // Per LUT camera: the columns and rows where it is the strongest contribution.
    const std::size_t n = lut.cameras.size();
    std::vector<std::vector<char>> columns(n, std::vector<char>(std::size_t(std::max(g.width, 0)), 0));
    std::vector<int> rowMin(n, g.height), rowMax(n, -1);
    for (int v = 0; v < g.height; ++v)
        for (int u = 0; u < g.width; ++u) {
            const auto c = lut.at(u, v, 0);
            if (c.empty() || c.camera >= n || c.weight == 0)
                continue;
            columns[c.camera][std::size_t(u)] = 1;
            rowMin[c.camera] = std::min(rowMin[c.camera], v);
            rowMax[c.camera] = std::max(rowMax[c.camera], v);
        }
    nlohmann::json cameras = nlohmann::json::array();
    for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
        const auto& cam = rig.cameras[i];
        const Eigen::Vector3d axis = cam.opticalAxis();
        nlohmann::json entry{{"slot", i},
                             {"id", cam.id},
                             {"yaw_deg", degrees(std::atan2(axis.y(), axis.x()))},
                             {"pitch_deg", degrees(std::asin(std::clamp(axis.z(), -1.0, 1.0)))},
                             {"fov_deg", degrees(cam.fovRadians)},
                             {"region", nullptr}};
        for (std::size_t j = 0; j < n; ++j)
            if (lut.cameras[j].id == cam.id && rowMax[j] >= 0)
                entry["region"] = region(columns[j], rowMin[j], rowMax[j]);
        cameras.push_back(entry);
    }
    doc["cameras"] = cameras;
    return doc;
}

} // namespace camhead::web
