// YamlReader: path-precise field reads for the OpenCV and Kalibr importers.
#include "yaml_reader.hpp"

#include <charconv>
#include <cmath>

namespace camhead::calib {

Result<YAML::Node> YamlReader::parse(const std::string& text, const std::string& source)
{
    std::string body = text;
    if (body.rfind("%YAML:", 0) == 0) {
        const auto end = body.find('\n');
        body = end == std::string::npos ? std::string() : body.substr(end + 1);
        if (body.rfind("---", 0) == 0) {
            const auto next = body.find('\n');
            body = next == std::string::npos ? std::string() : body.substr(next + 1);
        }
    }
    try {
        return YAML::Load(body);
    } catch (const YAML::Exception& e) {
        return fail(Errc::parse, source + ": not valid YAML: line " + std::to_string(e.mark.line + 1) +
                                     ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
    }
}

void YamlReader::problem(const std::string& path, const std::string& what)
{
    if (!error_)
        error_.emplace(Errc::parse, source_ + ": " + path + ": " + what);
}

YAML::Node YamlReader::member(const YAML::Node& map, const std::string& path, const char* key,
                              bool required)
{
    if (!map.IsMap()) {
        problem(path, "expected a map");
        return YAML::Node(YAML::NodeType::Undefined);
    }
    YAML::Node value = map[key];
    if (!value.IsDefined() || value.IsNull()) {
        if (required)
            problem(path + "." + key, "missing");
        return YAML::Node(YAML::NodeType::Undefined);
    }
    return value;
}

std::optional<double> YamlReader::scalar(const YAML::Node& node, const std::string& path)
{
    if (!node.IsScalar()) {
        problem(path, "expected a number");
        return std::nullopt;
    }
    const std::string& text = node.Scalar();
    double value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        problem(path, "\"" + text + "\" is not a finite number");
        return std::nullopt;
    }
    return value;
}

std::string YamlReader::string(const YAML::Node& map, const std::string& path, const char* key,
                               bool required, std::string fallback)
{
    YAML::Node value = member(map, path, key, required);
    if (!value)
        return fallback;
    if (!value.IsScalar()) {
        problem(path + "." + key, "expected a string");
        return fallback;
    }
    return value.Scalar();
}

double YamlReader::number(const YAML::Node& map, const std::string& path, const char* key,
                          bool required, double fallback)
{
    YAML::Node value = member(map, path, key, required);
    if (!value)
        return fallback;
    return scalar(value, path + "." + key).value_or(fallback);
}

std::vector<double> YamlReader::numbers(const YAML::Node& map, const std::string& path,
                                        const char* key, bool required, std::size_t minSize,
                                        std::size_t maxSize)
{
    YAML::Node value = member(map, path, key, required);
    if (!value)
        return {};
    const std::string where = path + "." + key;
    if (!value.IsSequence()) {
        problem(where, "expected a list of numbers");
        return {};
    }
    if (value.size() < minSize || value.size() > maxSize) {
        problem(where, "expected " +
                           (minSize == maxSize ? std::to_string(minSize)
                                               : std::to_string(minSize) + " to " +
                                                     std::to_string(maxSize)) +
                           " numbers, got " + std::to_string(value.size()));
        return {};
    }
    std::vector<double> result;
    for (std::size_t i = 0; i < value.size(); ++i) {
        auto item = scalar(value[i], where + "[" + std::to_string(i) + "]");
        if (!item)
            return {};
        result.push_back(*item);
    }
    return result;
}

std::optional<YamlMatrix> YamlReader::matrix(const YAML::Node& map, const std::string& path,
                                             const char* key, bool required)
{
    YAML::Node value = member(map, path, key, required);
    if (!value)
        return std::nullopt;
    const std::string where = path + "." + key;
    YamlMatrix result;
    if (value.IsMap()) {
        const double rows = number(value, where, "rows", true);
        const double cols = number(value, where, "cols", true);
        if (failed())
            return std::nullopt;
        if (rows < 1 || cols < 1 || rows > 16 || cols > 16 || rows != std::floor(rows) ||
            cols != std::floor(cols)) {
            problem(where, "rows and cols must be integers from 1 to 16");
            return std::nullopt;
        }
        result.rows = static_cast<int>(rows);
        result.cols = static_cast<int>(cols);
        const auto count = static_cast<std::size_t>(result.rows * result.cols);
        result.data = numbers(value, where, "data", true, count, count);
        if (failed())
            return std::nullopt;
        return result;
    }
    if (!value.IsSequence() || value.size() == 0) {
        problem(where, "expected an opencv-matrix or a list of rows");
        return std::nullopt;
    }
    if (!value[0].IsSequence()) { // a flat list: a column vector
        result.data = numbers(map, path, key, true, 1, 256);
        result.rows = static_cast<int>(result.data.size());
        result.cols = 1;
        return failed() ? std::nullopt : std::optional<YamlMatrix>(result);
    }
    result.rows = static_cast<int>(value.size());
    for (std::size_t row = 0; row < value.size(); ++row) {
        YAML::Node holder;
        holder["row"] = value[row];
        const auto values =
            numbers(holder, where + "[" + std::to_string(row) + "]", "row", true, 1, 16);
        if (failed())
            return std::nullopt;
        if (row == 0)
            result.cols = static_cast<int>(values.size());
        else if (static_cast<int>(values.size()) != result.cols) {
            problem(where + "[" + std::to_string(row) + "]", "rows differ in length");
            return std::nullopt;
        }
        result.data.insert(result.data.end(), values.begin(), values.end());
    }
    return result;
}

} // namespace camhead::calib
