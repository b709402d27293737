// The page's files, embedded at build time (embed_assets.cmake writes assets.cpp from
// firmware/web/page/ and the npm-built viewer).
#pragma once

#include <cstddef>
#include <string_view>

namespace camhead::web {

struct Asset {
    std::string_view path; // "/", "/app.js", "/vendor/pannellum.js", ...
    std::string_view mime;
    const unsigned char* data;
    std::size_t size;
};

// The asset served at `path`, or nullptr.
const Asset* findAsset(std::string_view path);

} // namespace camhead::web
