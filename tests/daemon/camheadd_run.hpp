// Running the built camheadd from a test: its path, a scratch folder, exit code and output of one run,
// and a daemon streaming in the background that a test talks to over its control socket.
#pragma once

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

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

// A shell command line, with stderr folded into the output.
inline Run runCommand(const std::string& command)
{
    Run r;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    REQUIRE(pipe);
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0)
        r.out.append(buf, n);
    const int status = pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// camheadd ARGS, with stderr folded into the output.
inline Run run(const std::string& args) { return runCommand(camheadd + " " + args); }

inline nlohmann::json readJson(const std::filesystem::path& file)
{
    std::ifstream in(file);
    REQUIRE(in);
    return nlohmann::json::parse(in);
}

// camheadd ARGS running in the background (ARGS hold --frames inf and --control SOCKET),
// stdout and stderr in `log`; ask() sends one request line over the socket.
class Background {
public:
    Background(const std::string& args, std::filesystem::path log, std::string socket)
        : log_(std::move(log)), socket_(std::move(socket))
    {
        pid_ = ::fork();
        REQUIRE(pid_ >= 0);
        if (pid_ == 0) {
            std::freopen(log_.c_str(), "w", stdout);
            std::freopen(log_.c_str(), "a", stderr);
            const std::string command = "exec " + camheadd + " " + args;
            ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
    }
    ~Background()
    {
        if (fd_ >= 0)
            ::close(fd_);
        (void)stop();
    }
    Background(const Background&) = delete;
    Background& operator=(const Background&) = delete;

    // Connects once the socket is there (the daemon is streaming); false after about 120 s.
    bool connect()
    {
        for (int i = 0; i < 2400 && fd_ < 0; ++i) {
            const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
            sockaddr_un a{};
            a.sun_family = AF_UNIX;
            std::strncpy(a.sun_path, socket_.c_str(), sizeof a.sun_path - 1);
            if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
                fd_ = s;
                break;
            }
            ::close(s);
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return fd_ >= 0;
    }
    // Sends `line` (bytes as given) and a newline, returns the parsed reply line.
    nlohmann::json ask(const std::string& line)
    {
        const std::string data = line + "\n";
        REQUIRE(::send(fd_, data.data(), data.size(), MSG_NOSIGNAL) == ssize_t(data.size()));
        for (;;) {
            if (auto nl = pending_.find('\n'); nl != std::string::npos) {
                auto reply = nlohmann::json::parse(pending_.substr(0, nl));
                pending_.erase(0, nl + 1);
                return reply;
            }
            char buf[4096];
            const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
            REQUIRE(n > 0);
            pending_.append(buf, std::size_t(n));
        }
    }
    // SIGTERM (or `signo`), wait: the exit code (-1 when killed by a signal).
    int stop(int signo = SIGTERM)
    {
        if (pid_ <= 0)
            return code_;
        ::kill(pid_, signo);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return code_;
    }
    std::string log() const
    {
        std::ifstream in(log_);
        return std::string((std::istreambuf_iterator<char>(in)), {});
    }

private:
    std::filesystem::path log_;
    std::string socket_;
    pid_t pid_ = -1;
    int fd_ = -1;
    int code_ = -1;
    std::string pending_;
};

} // namespace camhead::test
