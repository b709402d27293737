// JsonReader: path-precise field reads for every JSON input.
#include "camhead/base/json.hpp"

#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace camhead {

using nlohmann::json;

namespace {

// A value quoted in an error message: invalid UTF-8 in a string is replaced (U+FFFD) instead
// of making dump() throw type_error.316 while the error is being reported.
// A long value (a whole nested array) is cut to kQuoteLimit characters and "...", so that an
// error never carries a megabyte of the document.
constexpr std::size_t kQuoteLimit = 60;

std::string quoted(const json& value)
{
    // Documents are at most kMaxJsonDepth deep (parseJsonDocument), so dump() cannot recurse far.
    std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
    if (text.size() > kQuoteLimit) {
        text.resize(kQuoteLimit);
        // Do not cut a UTF-8 sequence in the middle.
        while (!text.empty() && (static_cast<unsigned char>(text.back()) & 0xC0) == 0x80)
            text.pop_back();
        if (!text.empty() && static_cast<unsigned char>(text.back()) >= 0xC0)
            text.pop_back();
        text += "...";
    }
    return text;
}

// The line of the first '[' or '{' that opens a level deeper than kMaxJsonDepth, or 0 when the
// document stays within it. A linear scan, before nlohmann parses (its parser, destructor and
// dump() recurse once per level: 100000 levels overflow the stack). Brackets inside strings,
// escaped quotes included, do not count.
std::size_t tooDeepLine(const std::string& text)
{
    std::size_t depth = 0;
    std::size_t line = 1;
    bool inString = false;
    bool escaped = false;
    for (char c : text) {
        if (c == '\n')
            ++line;
        if (inString) {
            if (escaped)
                escaped = false;
            else if (c == '\\')
                escaped = true;
            else if (c == '"')
                inString = false;
            continue;
        }
        switch (c) {
        case '"':
            inString = true;
            break;
        case '[':
        case '{':
            if (++depth > kMaxJsonDepth)
                return line;
            break;
        case ']':
        case '}':
            if (depth > 0)
                --depth;
            break;
        default:
            break;
        }
    }
    return 0;
}

// One open object or array of the document being parsed: its keys so far (objects), the key
// or index being read, and how many values it holds so far (arrays).
struct Scope {
    bool isObject = false;
    std::set<std::string> keys;
    std::string key;
    std::size_t index = 0;
};

// "$.sensors[2]" for the scopes enclosing the key being read.
std::string scopePath(const std::vector<Scope>& scopes)
{
    std::string path = "$";
    for (std::size_t i = 0; i + 1 < scopes.size(); ++i)
        path += scopes[i].key;
    return path;
}

} // namespace

Result<json> parseJsonDocument(const std::string& text, const std::string& source)
{
    if (const std::size_t line = tooDeepLine(text); line != 0)
        return fail(Errc::parse, source + ": not valid JSON: nested deeper than " +
                                     std::to_string(kMaxJsonDepth) + " levels at line " +
                                     std::to_string(line));
    // nlohmann's lexer ends the input at a NUL byte: "{...}\0anything" would parse as "{...}".
    if (const auto nul = text.find('\0'); nul != std::string::npos)
        return fail(Errc::parse, source + ": not valid JSON: a NUL byte at offset " + std::to_string(nul));
    // nlohmann keeps the last of two equal keys: {"gain": 1, "gain": 8} would silently read 8.
    // A parse callback sees every key; the first duplicate is reported with its path.
    std::vector<Scope> scopes;
    std::string duplicate;
    const auto noteKeys = [&](int, json::parse_event_t event, json& parsed) {
        switch (event) {
        case json::parse_event_t::object_start:
        case json::parse_event_t::array_start:
            if (!scopes.empty() && !scopes.back().isObject)
                scopes.back().key = "[" + std::to_string(scopes.back().index) + "]";
            scopes.push_back({event == json::parse_event_t::object_start, {}, {}, 0});
            break;
        case json::parse_event_t::key: {
            const auto& key = parsed.get_ref<const std::string&>();
            if (!scopes.back().keys.insert(key).second && duplicate.empty())
                duplicate = scopePath(scopes) + "." + key;
            scopes.back().key = "." + key;
            break;
        }
        case json::parse_event_t::object_end:
        case json::parse_event_t::array_end:
            scopes.pop_back();
            if (!scopes.empty())
                ++scopes.back().index;
            break;
        case json::parse_event_t::value:
            if (!scopes.empty())
                ++scopes.back().index;
            break;
        }
        return true;
    };
    try {
        json document = json::parse(text, noteKeys);
        if (!duplicate.empty())
            return fail(Errc::parse, source + ": " + duplicate + ": the key appears twice in its object");
        return document;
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
