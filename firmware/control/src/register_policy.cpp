// reg.write's guard: memory-layout registers, recognised from the register map data.
#include "camhead/control/register_policy.hpp"

#include <array>
#include <string_view>

namespace camhead::control {

bool memoryLayoutRegister(const regs::Register& reg)
{
    if (reg.description.find("bus address") != std::string_view::npos)
        return true;
    constexpr std::array<std::string_view, 9> layoutWords = {"ADDR",  "BASE",   "STRIDE", "SIZE",  "GEOMETRY",
                                                             "WIDTH", "HEIGHT", "ACTIVE", "FORMAT"};
    auto isLayoutWord = [&](std::string_view word) {
        while (!word.empty() && word.back() >= '0' && word.back() <= '9')
            word.remove_suffix(1); // array element: CAM_BASE3
        for (const auto w : layoutWords)
            if (word == w)
                return true;
        return false;
    };
    std::string_view name = reg.name;
    while (!name.empty()) {
        const auto underscore = name.find('_');
        if (isLayoutWord(name.substr(0, underscore)))
            return true;
        if (underscore == std::string_view::npos)
            break;
        name.remove_prefix(underscore + 1);
    }
    for (const auto& field : reg.fields)
        if (field.name == "WIDTH" || field.name == "HEIGHT")
            return true;
    return false;
}

} // namespace camhead::control
