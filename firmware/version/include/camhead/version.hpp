// What every camhead program prints for --version: one source for all of them.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <string_view>

namespace camhead {

// "0.1.0"
std::string_view projectVersion();
// `git describe --always --dirty --tags` of the source tree when it was configured ("unknown"
// outside a git checkout).
std::string_view gitDescribe();

// Two or more lines, newline-terminated:
//   <program> 0.1.0 (git a125948)
//   PL design panohead id 0x50414e01 version 1.0.0
std::string versionText(std::string_view program);

// The same as a JSON object: {"program", "version", "git", "designs": [{"name","id","version"}]}.
nlohmann::json versionJson(std::string_view program);

} // namespace camhead
