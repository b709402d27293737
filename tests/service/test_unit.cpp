// bsp/systemd: camheadd.service passes systemd-analyze verify (with its commands pointed at
// the built binaries), uses only flags camheadd has, and its user and groups come from
// camhead.sysusers.
#include "../flash/command.hpp"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

namespace fs = std::filesystem;
using camhead::test::runCommand;
using camhead::test::shellQuote;

namespace {

const fs::path systemdDir = fs::path(CAMHEAD_SOURCE_DIR) / "bsp" / "systemd";

std::string readAll(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    REQUIRE(in);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void writeAll(const fs::path& file, const std::string& text)
{
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
}

std::string replaceAll(std::string text, const std::string& from, const std::string& to)
{
    for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
        text.replace(at, from.size(), to);
    return text;
}

// The unit's logical lines: continuations (trailing backslash) joined.
std::string joinedLines(const std::string& unit)
{
    return replaceAll(unit, "\\\n", " ");
}

// Every "Key=value" of the unit with that key, in order.
std::vector<std::string> values(const std::string& unit, const std::string& key)
{
    std::vector<std::string> out;
    std::istringstream lines(joinedLines(unit));
    for (std::string line; std::getline(lines, line);)
        if (line.starts_with(key + "="))
            out.push_back(line.substr(key.size() + 1));
    return out;
}

bool haveTool(const std::string& name)
{
    return runCommand("command -v " + name + " >/dev/null").status == 0;
}

struct Scratch {
    Scratch()
    {
        dir = fs::temp_directory_path() / ("camhead-unit-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    ~Scratch() { fs::remove_all(dir); }
    fs::path dir;
};

} // namespace

// Cross builds run camheadd under the test's own qemu-user (tests/service/CMakeLists.txt).
#ifndef CAMHEAD_RUN_PREFIX
#define CAMHEAD_RUN_PREFIX ""
#endif

namespace {

// The --long-flags of a command line: every word that starts with "--" and a letter, up to
// its first character outside [a-z0-9-]. (No std::regex: g++ 12 under ASan warns inside it.)
std::vector<std::string> longFlags(const std::string& line)
{
    std::vector<std::string> out;
    std::istringstream words(line);
    for (std::string word; words >> word;) {
        if (word.size() < 3 || word.compare(0, 2, "--") != 0 || word[2] < 'a' || word[2] > 'z')
            continue;
        std::size_t end = 2;
        while (end < word.size() && ((word[end] >= 'a' && word[end] <= 'z') ||
                                     (word[end] >= '0' && word[end] <= '9') || word[end] == '-'))
            ++end;
        out.push_back(word.substr(0, end));
    }
    return out;
}

} // namespace

TEST_CASE("camheadd.service passes systemd-analyze verify with its commands at the built binaries",
          "[service]")
{
    if (!haveTool("systemd-analyze")) {
        WARN("SKIP: systemd-analyze is not installed (apt-get install systemd); camheadd.service "
             "not verified");
        return;
    }
    Scratch s;
    std::string unit = readAll(systemdDir / "camheadd.service");
    unit = replaceAll(unit, "/opt/camhead/current/bin/camheadd", CAMHEADD);
    unit = replaceAll(unit, "/usr/sbin/camhead-flash", CAMHEAD_FLASH);
    writeAll(s.dir / "camheadd.service", unit);
    auto r =
        runCommand("systemd-analyze verify --man=no " + shellQuote(s.dir / "camheadd.service"));
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK(r.output.empty()); // a warning (unknown key, bad value) is printed with status 0

    // The same check sees a misspelt key and a missing binary.
    writeAll(s.dir / "typo.service", replaceAll(unit, "ProtectHome=", "ProtectHomes="));
    auto typo = runCommand("systemd-analyze verify --man=no " + shellQuote(s.dir / "typo.service"));
    CHECK(typo.output.find("Unknown key 'ProtectHomes'") != std::string::npos);
    writeAll(s.dir / "missing.service", replaceAll(unit, CAMHEADD, "/nonexistent/camheadd"));
    CHECK(runCommand("systemd-analyze verify --man=no " + shellQuote(s.dir / "missing.service"))
              .status != 0);
}

TEST_CASE("camheadd.service streams until stopped, serves the control socket and treats exit 4 as "
          "success",
          "[service]")
{
    const std::string unit = readAll(systemdDir / "camheadd.service");
    const auto exec = values(unit, "ExecStart");
    REQUIRE(exec.size() == 1);
    const std::string& cmd = exec[0];
    CHECK(cmd.find("--frames inf") != std::string::npos);
    CHECK(cmd.find("--control /run/camhead/control.sock") != std::string::npos);
    CHECK(cmd.find("--output ") != std::string::npos);
    CHECK(values(unit, "Type") == std::vector<std::string>{"notify"});
    CHECK(values(unit, "SuccessExitStatus") == std::vector<std::string>{"4"});
    CHECK(values(unit, "RuntimeDirectory") == std::vector<std::string>{"camhead"});
    CHECK(values(unit, "User") == std::vector<std::string>{"camhead"});
    CHECK(values(unit, "ProtectSystem") == std::vector<std::string>{"strict"});
    CHECK(values(unit, "NoNewPrivileges") == std::vector<std::string>{"yes"});
    // The device nodes stay reachable: PrivateDevices= hides them, ProtectClock= implies
    // DeviceAllow=char-rtc (every other device denied), as would any DeviceAllow=.
    for (const char* key : {"PrivateDevices", "ProtectClock", "DeviceAllow", "DevicePolicy"}) {
        INFO(key);
        CHECK(values(unit, key).empty());
    }

    // Exit code 4 is camheadd's "stopped by SIGINT/SIGTERM", and every flag the unit passes
    // is one camheadd has.
    auto help = runCommand(std::string(CAMHEAD_RUN_PREFIX) + shellQuote(CAMHEADD) + " --help");
    REQUIRE(help.status == 0);
    CHECK(help.output.find("4 stopped by SIGINT/SIGTERM") != std::string::npos);
    int flags = 0;
    for (const std::string& name : longFlags(cmd)) {
        ++flags;
        INFO(name);
        CHECK((help.output.find(name + " ") != std::string::npos ||
               help.output.find(name + "]") != std::string::npos));
    }
    CHECK(flags >= 6);
}

TEST_CASE("camhead.sysusers makes the unit's user and every group it joins", "[service]")
{
    if (!haveTool("systemd-sysusers")) {
        WARN("SKIP: systemd-sysusers is not installed; camhead.sysusers not checked");
        return;
    }
    Scratch s;
    fs::create_directories(s.dir / "etc");
    auto r = runCommand("systemd-sysusers --root=" + shellQuote(s.dir) + " " +
                        shellQuote(systemdDir / "camhead.sysusers"));
    INFO(r.output);
    REQUIRE(r.status == 0);
    const std::string passwd = readAll(s.dir / "etc/passwd");
    const std::string group = readAll(s.dir / "etc/group");
    CHECK(("\n" + passwd).find("\ncamhead:") != std::string::npos);
    const std::string unit = readAll(systemdDir / "camheadd.service");
    std::set<std::string> groups;
    for (const auto& line : values(unit, "Group"))
        groups.insert(line);
    for (const auto& line : values(unit, "SupplementaryGroups")) {
        std::istringstream words(line);
        for (std::string g; words >> g;)
            groups.insert(g);
    }
    CHECK(groups.count("i2c") == 1);
    for (const auto& g : groups) {
        INFO("group " << g);
        CHECK(("\n" + group).find("\n" + g + ":") != std::string::npos);
    }
    // The udev rules hand the devices to exactly those groups.
    const std::string rules = readAll(systemdDir / "60-camhead.rules");
    for (std::size_t at = rules.find("GROUP=\""); at != std::string::npos;
         at = rules.find("GROUP=\"", at + 1)) {
        const std::size_t from = at + 7, to = rules.find('"', from);
        REQUIRE(to != std::string::npos);
        const std::string owner = rules.substr(from, to - from);
        INFO("rules group " << owner);
        CHECK(groups.count(owner) == 1);
    }
}
