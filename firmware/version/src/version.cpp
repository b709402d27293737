#include "camhead/version.hpp"

#include "camhead/regs/regmap.hpp"
#include "version_info.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>

namespace camhead {

namespace {

std::string hex32(std::uint32_t value)
{
    char text[16];
    std::snprintf(text, sizeof text, "0x%08x", value);
    return text;
}

std::string dotted(std::uint32_t version)
{
    return std::to_string(version >> 16) + "." + std::to_string((version >> 8) & 0xff) + "." +
           std::to_string(version & 0xff);
}

} // namespace

std::string_view projectVersion() { return CAMHEAD_VERSION_STRING; }
std::string_view gitDescribe() { return CAMHEAD_GIT_DESCRIBE; }

std::string versionText(std::string_view program)
{
    std::string text = std::string(program) + " " + std::string(projectVersion()) + " (git " +
                       std::string(gitDescribe()) + ")\n";
    for (const regs::Design* design : regs::designs())
        text += "PL design " + std::string(design->name) + " id " + hex32(design->id) +
                " version " + dotted(design->version) + "\n";
    return text;
}

nlohmann::json versionJson(std::string_view program)
{
    nlohmann::json designs = nlohmann::json::array();
    for (const regs::Design* design : regs::designs())
        designs.push_back({{"name", std::string(design->name)},
                           {"id", hex32(design->id)},
                           {"version", dotted(design->version)}});
    return {{"program", std::string(program)},
            {"version", std::string(projectVersion())},
            {"git", std::string(gitDescribe())},
            {"designs", designs}};
}

} // namespace camhead
