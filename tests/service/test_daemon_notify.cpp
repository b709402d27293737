// camheadd under a listening NOTIFY_SOCKET, as systemd runs it (bsp/systemd/camheadd.service,
// Type=notify): READY=1 after the first panorama, WATCHDOG=1 per frame, STOPPING=1 on SIGTERM.
#include "notify_socket.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using camhead::test::NotifySocket;

namespace {

// camheadd ARGS in the background with NOTIFY_SOCKET set, output in a log file.
class Daemon {
public:
    Daemon(const std::string& args, const std::string& notifySocket, const fs::path& log)
    {
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            ::setenv("NOTIFY_SOCKET", notifySocket.c_str(), 1);
            ::unsetenv("WATCHDOG_USEC");
            ::unsetenv("WATCHDOG_PID");
            std::freopen(log.c_str(), "w", stdout);
            std::freopen(log.c_str(), "a", stderr);
            const std::string command = std::string("exec ") + CAMHEADD + " " + args;
            ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
    }
    ~Daemon()
    {
        if (pid_ > 0 && !exited_) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
    }
    // Exit status once it ended, else -1 (does not wait).
    int poll()
    {
        if (exited_)
            return code_;
        int status = 0;
        if (::waitpid(pid_, &status, WNOHANG) == pid_) {
            exited_ = true;
            code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        }
        return exited_ ? code_ : -1;
    }
    int wait()
    {
        while (poll() < 0)
            ::usleep(20000);
        return code_;
    }
    void signal(int sig) { ::kill(pid_, sig); }

private:
    pid_t pid_ = -1;
    bool exited_ = false;
    int code_ = -1;
};

// Every notification until the daemon exits (read while it runs: a full queue would block it).
std::vector<std::string> collect(Daemon& daemon, NotifySocket& socket, int& code)
{
    std::vector<std::string> messages;
    while ((code = daemon.poll()) < 0)
        if (auto m = socket.receive(100); !m.empty())
            messages.push_back(m);
    for (auto m = socket.receive(); !m.empty(); m = socket.receive())
        messages.push_back(m);
    return messages;
}

std::string logOf(const fs::path& file)
{
    std::string text;
    if (FILE* f = std::fopen(file.c_str(), "r")) {
        char buf[4096];
        for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;)
            text.append(buf, n);
        std::fclose(f);
    }
    return text;
}

const std::string quick = "--board emu-ring8 --size 64x32 --no-noise --no-lut-cache";

fs::path scratchLog(const std::string& name)
{
    const auto dir = fs::path(CAMHEAD_BINARY_DIR) / "tests" / "service" / "scratch";
    fs::create_directories(dir);
    return dir / (name + ".log");
}

} // namespace

TEST_CASE("camheadd sends READY=1 after its first panorama and WATCHDOG=1 per frame", "[service]")
{
    NotifySocket socket;
    const auto log = scratchLog("frames3");
    Daemon daemon(quick + " --frames 3", socket.path(), log);
    int code = -1;
    const auto messages = collect(daemon, socket, code);
    INFO(logOf(log));
    CHECK(code == 0);
    std::size_t ready = 0, watchdogs = 0, watchdogsBeforeReady = 0;
    for (const auto& m : messages) {
        INFO(m);
        if (m == "READY=1")
            ++ready;
        else if (m == "WATCHDOG=1")
            (ready ? watchdogs : watchdogsBeforeReady)++;
        else
            CHECK(m.starts_with("STATUS="));
    }
    CHECK(ready == 1);
    CHECK(watchdogsBeforeReady == 0);
    CHECK(watchdogs == 3);
}

TEST_CASE("camheadd does not send READY=1 when bring-up fails", "[service]")
{
    NotifySocket socket;
    const auto log = scratchLog("mismatch");
    Daemon daemon(quick + " --frames 3 --inject design-mismatch", socket.path(), log);
    int code = -1;
    const auto messages = collect(daemon, socket, code);
    INFO(logOf(log));
    CHECK(code == 5);
    for (const auto& m : messages)
        CHECK(m != "READY=1");
}

TEST_CASE("camheadd --frames inf: READY=1, then SIGTERM sends STOPPING=1 and exits 4", "[service]")
{
    NotifySocket socket;
    const auto log = scratchLog("inf");
    Daemon daemon(quick + " --frames inf", socket.path(), log);
    bool ready = false;
    while (!ready && daemon.poll() < 0)
        ready = socket.receive(100) == "READY=1";
    INFO(logOf(log));
    REQUIRE(ready);
    daemon.signal(SIGTERM);
    int code = -1;
    const auto messages = collect(daemon, socket, code);
    CHECK(code == 4);
    CHECK(std::find(messages.begin(), messages.end(), "STOPPING=1") != messages.end());
}
