#include "cli.hpp"

#include <cctype>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>

namespace camhead::calibcli {

bool jsonOutput = false;

std::string dumpJson(const nlohmann::json& j)
{
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

int failWith(const std::string& message, int status)
{
    if (jsonOutput)
        std::cout << dumpJson({{"ok", false}, {"error", message}, {"exit", status}}) << "\n";
    else
        std::cerr << "camhead-calib: " << message << "\n";
    return status;
}

double number(const std::string& option, const std::string& text)
{
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(v))
        throw UsageError{option + ": \"" + text + "\" is not a number"};
    return v;
}

long long wholeNumber(const std::string& option, const std::string& text, long long lo, long long hi)
{
    bool digits = !text.empty() && text.size() <= 18;
    for (std::size_t i = 0; digits && i < text.size(); ++i)
        digits = std::isdigit(static_cast<unsigned char>(text[i])) || (i == 0 && text[i] == '-' && text.size() > 1);
    if (!digits)
        throw UsageError{option + ": \"" + text + "\" is not a whole decimal number"};
    const long long v = std::stoll(text);
    if (v < lo || v > hi)
        throw UsageError{option + ": " + text + " is outside " + std::to_string(lo) + ".." +
                         std::to_string(hi)};
    return v;
}

std::string optionValue(int argc, char** argv, int& i)
{
    if (i + 1 >= argc)
        throw UsageError{std::string(argv[i]) + " needs a value"};
    return argv[++i];
}

void refuseOutInside(const std::string& out, const std::string& dir, const std::string& option)
{
    std::error_code ec;
    const auto outPath = std::filesystem::weakly_canonical(out, ec);
    const auto dirPath = std::filesystem::weakly_canonical(dir, ec);
    if (!ec && outPath.parent_path() == dirPath)
        throw UsageError{out + " is inside " + option + " " + dir + ": it would replace the capture"};
}

bool samePath(const std::string& a, const std::string& b)
{
    std::error_code ea, eb;
    const auto ca = std::filesystem::weakly_canonical(a, ea), cb = std::filesystem::weakly_canonical(b, eb);
    return ea || eb ? a == b : ca == cb;
}

} // namespace camhead::calibcli
