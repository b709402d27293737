// camhead-calib's command-line plumbing shared by its commands: exit codes, --json output,
// usage errors and option values.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace camhead::calibcli {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// Set by main when --json stands anywhere on the command line.
extern bool jsonOutput;

// Thrown by argument parsing; main prints it with the usage text and exits 2.
struct UsageError {
    std::string message;
};

// JSON text; bytes that are not UTF-8 (file names, messages) are replaced, never thrown.
std::string dumpJson(const nlohmann::json& j);

// A failure: the one-line message on stderr, or the JSON error object on stdout. Returns status.
int failWith(const std::string& message, int status);

// A finite number, or a usage error naming the option.
double number(const std::string& option, const std::string& text);

// A whole decimal number between lo and hi ("1e3", "2.0", "0x10" and "+5" are refused).
long long wholeNumber(const std::string& option, const std::string& text, long long lo, long long hi);

// The value after option argv[i] (i moves onto it), or a usage error naming the option.
std::string optionValue(int argc, char** argv, int& i);

// A usage error when `out` would land inside the capture directory `dir` (named by `option`):
// writing there would replace or mix with the capture.
void refuseOutInside(const std::string& out, const std::string& dir, const std::string& option);

// The two names are the same file (after resolving . and .. and links; as text when either
// cannot be resolved).
bool samePath(const std::string& a, const std::string& b);

} // namespace camhead::calibcli
