// Register names and values as camhead-diag takes them, shared by every access path.
#include "regref.hpp"

#include <charconv>
#include <ctime>
#include <vector>

namespace camhead::diag {

std::string RegisterRef::name() const
{
    std::string text = std::string(instance->name) + "." + std::string(reg->name);
    if (field)
        text += "." + std::string(field->name);
    return text;
}

Result<RegisterRef> resolveRegister(const regs::Design& design, const std::string& text)
{
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (;;) {
        const auto dot = text.find('.', start);
        parts.push_back(text.substr(start, dot - start));
        if (dot == std::string::npos)
            break;
        start = dot + 1;
    }
    if (parts.size() < 2 || parts.size() > 3)
        return fail(Errc::invalid_argument, "'" + text + "' is not INSTANCE.REGISTER[.FIELD]");
    RegisterRef ref;
    ref.instance = design.findInstance(parts[0]);
    if (!ref.instance) {
        std::string names;
        for (const auto& instance : design.instances)
            names += (names.empty() ? "" : " ") + std::string(instance.name);
        return fail(Errc::not_found, "design " + std::string(design.name) + " has no instance '" +
                                         parts[0] + "' (instances: " + names + ")");
    }
    ref.reg = ref.instance->ip->findRegister(parts[1]);
    if (!ref.reg)
        return fail(Errc::not_found, std::string(ref.instance->ip->name) + " (" + parts[0] +
                                         ") has no register '" + parts[1] + "'");
    if (parts.size() == 3) {
        ref.field = ref.reg->findField(parts[2]);
        if (!ref.field)
            return fail(Errc::not_found, parts[0] + "." + parts[1] + " has no field '" + parts[2] + "'");
    }
    return ref;
}

std::string fieldText(const regs::Field& field, std::uint32_t value)
{
    std::string text = std::to_string(value);
    if (const auto* e = field.findEnum(value))
        text += " (" + std::string(e->name) + ")";
    return text;
}

std::optional<std::uint32_t> fieldValue(const regs::Field& field, const std::string& text)
{
    if (const auto* e = field.findEnum(text))
        return e->value;
    const std::uint64_t max = field.width >= 32 ? 0xffffffffu : (1ull << field.width) - 1;
    auto value = parseNumber(text, max);
    return value ? std::optional<std::uint32_t>(std::uint32_t(*value)) : std::nullopt;
}

std::uint32_t readBackMask(const regs::Register& reg)
{
    if (reg.access != regs::Access::rw)
        return 0;
    if (reg.fields.empty())
        return 0xffffffffu;
    std::uint32_t mask = 0;
    for (const auto& field : reg.fields)
        if (field.access == regs::Access::rw)
            mask |= field.mask();
    return mask;
}

std::optional<std::uint64_t> parseNumber(const std::string& text, std::uint64_t max)
{
    std::string_view digits = text;
    int base = 10;
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
        digits.remove_prefix(2);
        base = 16;
    }
    std::uint64_t value = 0;
    auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value, base);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || value > max)
        return std::nullopt;
    return value;
}

std::string buildTimeText(std::uint32_t timestamp)
{
    if (!timestamp)
        return "not recorded";
    const std::time_t t = std::time_t(timestamp);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
    return text;
}

} // namespace camhead::diag
