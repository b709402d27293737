// JsonReader: path-precise field reads for every JSON input.
#include "camhead/json/reader.hpp"

#include <cmath>

namespace camhead {

using nlohmann::json;

namespace {

// A value quoted in an error message: invalid UTF-8 in a string is replaced (U+FFFD) instead
// of making dump() throw type_error.316 while the error is being reported.
std::string quoted(const json& value)
{
    return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

} // namespace

Result<json> parseJsonDocument(const std::string& text, const std::string& source)
{
    try {
        return json::parse(text);
    } catch (const json::exception& e) {
        // what() is "[json.exception.parse_error.101] parse error at line L, column C: ...",
        // or out_of_range.406 for a number that overflows a double (1e999): every nlohmann
        // exception is a reason to refuse the document, none may escape to abort a program.
        std::string what = e.what();
        if (auto bracket = what.find("] "); bracket != std::string::npos)
            what.erase(0, bracket + 2);
        // "last read: '...'" quotes the input, which may be ill-formed UTF-8: keep the
        // message ASCII, so that it can itself go into a JSON reply without dump() throwing.
        for (char& c : what)
            if (static_cast<unsigned char>(c) >= 0x80)
                c = '?';
        return fail(Errc::parse, source + ": not valid JSON: " + what);
    }
}

void JsonReader::problem(const std::string& path, const std::string& what)
{
    if (!error_)
        error_.emplace(Errc::parse, source_ + ": " + path + ": " + what);
}

const json* JsonReader::member(const json& object, const std::string& path, const char* key,
                               bool required)
{
    if (!object.is_object()) {
        problem(path, "expected an object");
        return nullptr;
    }
    auto it = object.find(key);
    if (it == object.end()) {
        if (required)
            problem(path + "." + key, "missing");
        return nullptr;
    }
    return &*it;
}

std::string JsonReader::string(const json& object, const std::string& path, const char* key,
                               bool required, std::string fallback)
{
    const json* value = member(object, path, key, required);
    if (!value)
        return fallback;
    if (!value->is_string()) {
        problem(path + "." + key, "expected a string, got " + quoted(*value));
        return fallback;
    }
    return value->get<std::string>();
}

double JsonReader::number(const json& object, const std::string& path, const char* key,
                          bool required, double fallback)
{
    const json* value = member(object, path, key, required);
    if (!value)
        return fallback;
    if (!value->is_number()) {
        problem(path + "." + key, "expected a number, got " + quoted(*value));
        return fallback;
    }
    return value->get<double>();
}

std::vector<double> JsonReader::numbers(const json& object, const std::string& path,
                                        const char* key, bool required, std::size_t minSize,
                                        std::size_t maxSize)
{
    const json* value = member(object, path, key, required);
    if (!value)
        return {};
    const std::string where = path + "." + key;
    if (!value->is_array()) {
        problem(where, "expected an array of numbers, got " + quoted(*value));
        return {};
    }
    if (value->size() < minSize || value->size() > maxSize) {
        problem(where, "expected " +
                           (minSize == maxSize ? std::to_string(minSize)
                                               : std::to_string(minSize) + " to " +
                                                     std::to_string(maxSize)) +
                           " numbers, got " + std::to_string(value->size()));
        return {};
    }
    std::vector<double> result;
    for (std::size_t i = 0; i < value->size(); ++i) {
        const json& item = (*value)[i];
        if (!item.is_number()) {
            problem(where + "[" + std::to_string(i) + "]",
                    "expected a number, got " + quoted(item));
            return {};
        }
        result.push_back(item.get<double>());
    }
    return result;
}

std::uint64_t JsonReader::integer(const json& object, const std::string& path, const char* key,
                                 bool required, std::uint64_t fallback, std::uint64_t max)
{
    const json* value = member(object, path, key, required);
    if (!value)
        return fallback;
    std::uint64_t result = 0;
    const std::string where = path + "." + key;
    if (value->is_number_unsigned()) {
        result = value->get<std::uint64_t>();
    } else if (value->is_string()) {
        const auto text = value->get<std::string>();
        std::size_t used = 0;
        try {
            result = std::stoull(text, &used, 0);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != text.size()) {
            problem(where, "\"" + text + "\" is not a number");
            return fallback;
        }
    } else {
        problem(where, "expected a non-negative integer, got " + quoted(*value));
        return fallback;
    }
    if (result > max) {
        problem(where, hex(result) + " is above the maximum " + hex(max));
        return fallback;
    }
    return result;
}

bool JsonReader::boolean(const json& object, const std::string& path, const char* key, bool fallback)
{
    const json* value = member(object, path, key, false);
    if (!value)
        return fallback;
    if (!value->is_boolean()) {
        problem(path + "." + key, "expected true or false, got " + quoted(*value));
        return fallback;
    }
    return value->get<bool>();
}

const json* JsonReader::array(const json& object, const std::string& path, const char* key)
{
    const json* value = member(object, path, key, false);
    if (value && !value->is_array()) {
        problem(path + "." + key, "expected an array");
        return nullptr;
    }
    return value;
}

void JsonReader::onlyKeys(const json& object, const std::string& path,
                          const std::set<std::string>& known)
{
    if (!object.is_object())
        return;
    for (const auto& [key, value] : object.items())
        if (!known.contains(key))
            problem(path + "." + key, "unknown key");
}

} // namespace camhead
