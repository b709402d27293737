// Running the built camheadd from a test: its path, a scratch folder, exit code and output of one run.
#pragma once

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

namespace camhead::test {

#ifndef CAMHEAD_RUN_PREFIX
#define CAMHEAD_RUN_PREFIX ""
#endif
inline const std::string camheaddPath = std::string(CAMHEAD_BINARY_DIR) + "/firmware/app/camheadd";
inline const std::string camheadd = CAMHEAD_RUN_PREFIX + camheaddPath;

// An empty folder under the build tree (tests/camheadd/scratch/NAME).
inline std::filesystem::path scratch(const std::string& name)
{
    auto dir = std::filesystem::path(CAMHEAD_BINARY_DIR) / "tests" / "camheadd" / "scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

struct Run {
    int code = -1;
    std::string out; // stdout and stderr
};

// camheadd ARGS, with stderr folded into the output.
inline Run run(const std::string& args)
{
    Run r;
    FILE* pipe = popen((camheadd + " " + args + " 2>&1").c_str(), "r");
    REQUIRE(pipe);
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0)
        r.out.append(buf, n);
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

inline nlohmann::json readJson(const std::filesystem::path& file)
{
    std::ifstream in(file);
    REQUIRE(in);
    return nlohmann::json::parse(in);
}

} // namespace camhead::test
