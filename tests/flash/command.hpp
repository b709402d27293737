// Runs a shell command from a test and captures its exit status and output (stdout + stderr).
#pragma once

#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace camhead::test {

struct CommandResult {
    int status = -1; // exit status, -1 when it did not exit normally
    std::string output;
};

inline CommandResult runCommand(const std::string& command)
{
    CommandResult result;
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (!pipe)
        return result;
    char buffer[4096];
    std::size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
        result.output.append(buffer, n);
    const int raw = ::pclose(pipe);
    result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    return result;
}

// Single-quoted for /bin/sh.
inline std::string shellQuote(const std::string& text)
{
    std::string out = "'";
    for (char c : text)
        out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

} // namespace camhead::test
