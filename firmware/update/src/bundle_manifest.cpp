// The signed manifest of a firmware bundle: version, board, design and every payload's size and hash.
#include "camhead/update/bundle_manifest.hpp"

#include "camhead/base/json.hpp"
#include <nlohmann/json.hpp>

#include <set>

namespace camhead::update {

using nlohmann::json;

bool isSafeSlotPath(const std::string& path)
{
    if (path.empty() || path.size() > 99 || path.front() == '/' || path.back() == '/')
        return false;
    std::size_t start = 0;
    while (start <= path.size()) {
        auto end = path.find('/', start);
        if (end == std::string::npos)
            end = path.size();
        const std::string segment = path.substr(start, end - start);
        if (segment.empty() || segment == "." || segment == "..")
            return false;
        for (char c : segment) {
            const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                               (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-' || c == '+';
            if (!plain)
                return false;
        }
        start = end + 1;
    }
    return true;
}

Result<BundleManifest> BundleManifest::parse(const std::string& text, const std::string& what)
{
    auto bad = [&](const std::string& problem) { return fail(Errc::parse, what + ": " + problem); };
    auto document = parseJsonDocument(text, what); // a key twice is refused: no parser may read another value
    if (!document)
        return fail(document.error());
    const json& doc = *document;
    if (!doc.is_object())
        return bad("not a JSON object");
    auto str = [&](const json& o, const char* key, std::string& out) {
        auto it = o.find(key);
        if (it == o.end() || !it->is_string())
            return false;
        out = it->get<std::string>();
        return true;
    };
    BundleManifest m;
    std::string fmt, version;
    if (!str(doc, "format", fmt) || fmt != format)
        return bad(std::string("format is not \"") + format + "\"");
    if (!str(doc, "board", m.board) || m.board.empty())
        return bad("missing \"board\"");
    if (!str(doc, "design", m.design))
        return bad("missing \"design\"");
    if (!str(doc, "version", version))
        return bad("missing \"version\"");
    auto parsed = Version::parse(version);
    if (!parsed)
        return bad(parsed.error().message());
    m.version = *parsed;
    auto payloads = doc.find("payloads");
    if (payloads == doc.end() || !payloads->is_array())
        return bad("missing \"payloads\" array");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < payloads->size(); ++i) {
        const json& p = (*payloads)[i];
        const std::string where = "payloads[" + std::to_string(i) + "]";
        Payload item;
        if (!p.is_object() || !str(p, "path", item.path) || !str(p, "kind", item.kind) ||
            !str(p, "sha256", item.sha256))
            return bad(where + ": needs path, kind and sha256 strings");
        if (!isSafeSlotPath(item.path) || item.path.starts_with("manifest."))
            return bad(where + ": unsafe path \"" + item.path + "\"");
        if (!seen.insert(item.path).second)
            return bad(where + ": " + item.path + " listed twice");
        if (item.sha256.size() != 64 || item.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
            return bad(where + ": sha256 is not 64 lower-case hex digits");
        auto size = p.find("size");
        auto mode = p.find("mode");
        if (size == p.end() || !size->is_number_unsigned() || mode == p.end() || !mode->is_number_unsigned() ||
            mode->get<std::uint64_t>() > 0777)
            return bad(where + ": needs a size and a mode (at most 0777)");
        item.size = size->get<std::uint64_t>();
        item.mode = static_cast<unsigned>(mode->get<std::uint64_t>());
        m.payloads.push_back(std::move(item));
    }
    return m;
}

std::string BundleManifest::toJson() const
{
    json doc = {{"format", format}, {"board", board}, {"design", design},
                {"version", version.toString()}, {"payloads", json::array()}};
    for (const auto& p : payloads)
        doc["payloads"].push_back({{"path", p.path}, {"kind", p.kind}, {"size", p.size},
                                   {"sha256", p.sha256}, {"mode", p.mode}});
    return doc.dump(2) + "\n";
}

std::uint64_t BundleManifest::payloadBytes() const
{
    std::uint64_t total = 0;
    for (const auto& p : payloads)
        total += p.size;
    return total;
}

const Payload* BundleManifest::find(const std::string& path) const
{
    for (const auto& p : payloads)
        if (p.path == path)
            return &p;
    return nullptr;
}

} // namespace camhead::update
