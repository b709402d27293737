// Look-ups over the generated register-map tables (regmap.hpp).
#include "camhead/regs/regmap.hpp"

#include <algorithm>
#include <array>
#include <utility>

namespace camhead::regs {

namespace {

constexpr std::array<std::pair<Access, std::string_view>, 5> accessNames{{
    {Access::rw, "rw"},
    {Access::ro, "ro"},
    {Access::wo, "wo"},
    {Access::rc, "rc"},
    {Access::w1c, "w1c"},
}};

// The element of `items` whose name is `name`, or nullptr.
template <typename T>
const T* findByName(std::span<const T> items, std::string_view name)
{
    auto it = std::ranges::find(items, name, &T::name);
    return it == items.end() ? nullptr : &*it;
}

} // namespace

/// \brief The source spelling of an access class: "rw", "ro", "wo", "rc", "w1c".
std::string_view accessName(Access access)
{
    for (const auto& [value, name] : accessNames)
        if (value == access)
            return name;
    return "?";
}

/// \brief The access class spelled `name` (exactly, lower case), or nothing.
std::optional<Access> parseAccess(std::string_view name)
{
    for (const auto& [value, spelling] : accessNames)
        if (spelling == name)
            return value;
    return std::nullopt;
}

/// \brief The enumerator of this field with numeric `value`, or nullptr.
const EnumValue* Field::findEnum(std::uint32_t value) const
{
    auto it = std::ranges::find(enums, value, &EnumValue::value);
    return it == enums.end() ? nullptr : &*it;
}

/// \brief The enumerator of this field named `name`, or nullptr.
const EnumValue* Field::findEnum(std::string_view enumName) const
{
    return findByName(enums, enumName);
}

/// \brief The field named `name`, or nullptr.
const Field* Register::findField(std::string_view fieldName) const
{
    return findByName(fields, fieldName);
}

/// \brief The register named `name` (array elements as HIST0..HIST63), or nullptr.
const Register* IpCore::findRegister(std::string_view registerName) const
{
    return findByName(registers, registerName);
}

/// \brief The register at byte `offset` in the window, or nullptr.
const Register* IpCore::findRegister(std::uint32_t registerOffset) const
{
    auto it = std::ranges::find(registers, registerOffset, &Register::offset);
    return it == registers.end() ? nullptr : &*it;
}

/// \brief The instance named `name` ("camrx3"), or nullptr.
const Instance* Design::findInstance(std::string_view instanceName) const
{
    return findByName(instances, instanceName);
}

/// \brief The IP core named `name` ("camrx"), or nullptr.
const IpCore* Design::findIpCore(std::string_view ipName) const
{
    auto it = std::ranges::find_if(ipCores, [ipName](const IpCore* ip) { return ip->name == ipName; });
    return it == ipCores.end() ? nullptr : *it;
}

/// \brief The value of capability `name` ("cameras"), or nothing.
std::optional<std::uint32_t> Design::capability(std::string_view capabilityName) const
{
    const Capability* found = findByName(capabilities, capabilityName);
    if (!found)
        return std::nullopt;
    return found->value;
}

/// \brief The design named `name` compiled into this build, or nullptr.
const Design* findDesign(std::string_view name)
{
    auto all = designs();
    auto it = std::ranges::find_if(all, [name](const Design* design) { return design->name == name; });
    return it == all.end() ? nullptr : *it;
}

/// \brief The design whose sysid DESIGN_ID reads `id`, or nullptr.
const Design* findDesignById(std::uint32_t id)
{
    auto all = designs();
    auto it = std::ranges::find_if(all, [id](const Design* design) { return design->id == id; });
    return it == all.end() ? nullptr : *it;
}

} // namespace camhead::regs
