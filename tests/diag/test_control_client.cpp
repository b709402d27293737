// camhead-diag's control-socket client against a fake daemon that answers with scripted lines.
#include "control_client.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <string>
#include <sys/socket.h>
#include <sys/un.h>
#include <thread>
#include <unistd.h>
#include <vector>

using camhead::Errc;
using camhead::diag::ControlClient;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

// Listens on a fresh socket; for each request line it records the line and
// sends the next scripted reply (a function of the request), or closes the
// connection when the script says so.
class FakeDaemon {
public:
    using Reply = std::function<std::optional<std::string>(const json& request)>;

    explicit FakeDaemon(std::vector<Reply> script) : script_(std::move(script))
    {
        static int counter = 0;
        path_ = (std::filesystem::temp_directory_path() /
                 ("camhead-diag-fake-" + std::to_string(::getpid()) + "-" + std::to_string(++counter)))
                    .string();
        listener_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::strncpy(address.sun_path, path_.c_str(), sizeof address.sun_path - 1);
        REQUIRE(::bind(listener_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0);
        REQUIRE(::listen(listener_, 1) == 0);
        thread_ = std::thread([this] { serve(); });
    }
    ~FakeDaemon()
    {
        ::shutdown(listener_, SHUT_RDWR);
        if (thread_.joinable())
            thread_.join();
        ::close(listener_);
        ::unlink(path_.c_str());
    }
    const std::string& path() const { return path_; }
    // The requests received, once the client has hung up.
    const std::vector<json>& requests()
    {
        if (thread_.joinable())
            thread_.join();
        return requests_;
    }

private:
    void serve()
    {
        const int fd = ::accept(listener_, nullptr, nullptr);
        if (fd < 0)
            return;
        std::string buffer;
        for (const auto& reply : script_) {
            std::size_t newline;
            while ((newline = buffer.find('\n')) == std::string::npos) {
                char chunk[512];
                const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
                if (n <= 0) {
                    ::close(fd);
                    return;
                }
                buffer.append(chunk, std::size_t(n));
            }
            requests_.push_back(json::parse(buffer.substr(0, newline)));
            buffer.erase(0, newline + 1);
            auto line = reply(requests_.back());
            if (!line) { // hang up on the client
                ::close(fd);
                return;
            }
            const std::string out = *line + "\n";
            (void)::send(fd, out.data(), out.size(), MSG_NOSIGNAL);
        }
        // Wait for the client to hang up before closing, so replies are not cut short.
        char c;
        while (::recv(fd, &c, 1, 0) > 0) {
        }
        ::close(fd);
    }

    std::vector<Reply> script_;
    std::string path_;
    int listener_ = -1;
    std::thread thread_;
    std::vector<json> requests_;
};

FakeDaemon::Reply answer(json fields)
{
    return [fields](const json& request) -> std::optional<std::string> {
        json reply = fields;
        reply["id"] = request["id"];
        return reply.dump();
    };
}

} // namespace

TEST_CASE("the client sends one JSON line per request and returns the reply fields", "[diag]")
{
    FakeDaemon daemon({answer({{"ok", true}, {"value", 0x43414d48u}}),
                       answer({{"ok", true}, {"value", 7}})});
    {
        auto client = ControlClient::connect(daemon.path(), 2000ms);
        REQUIRE(client);
        auto value = (*client)->readRegister("sysid", 0);
        REQUIRE(value);
        CHECK(*value == 0x43414d48u);
        auto back = (*client)->writeRegister("sysid", 0x14, 7);
        REQUIRE(back);
        CHECK(*back == 7);
    }
    REQUIRE(daemon.requests().size() == 2);
    CHECK(daemon.requests()[0]["cmd"] == "reg.read");
    CHECK(daemon.requests()[0]["instance"] == "sysid");
    CHECK(daemon.requests()[1]["cmd"] == "reg.write");
    CHECK(daemon.requests()[1]["value"] == 7);
    CHECK(daemon.requests()[0]["id"] != daemon.requests()[1]["id"]);
}

TEST_CASE("a refusal from the daemon carries its message", "[diag]")
{
    FakeDaemon daemon({answer({{"ok", false}, {"error", "sysid.MAGIC is read-only"}})});
    auto client = ControlClient::connect(daemon.path(), 2000ms);
    REQUIRE(client);
    auto result = (*client)->writeRegister("sysid", 0, 1);
    REQUIRE_FALSE(result);
    CHECK(result.error().code() == Errc::refused);
    CHECK(result.error().message() == "camheadd refused reg.write: sysid.MAGIC is read-only");
}

TEST_CASE("malformed replies are errors naming the problem", "[diag]")
{
    auto raw = [](std::string line) {
        return [line](const json&) -> std::optional<std::string> { return line; };
    };
    struct Case {
        FakeDaemon::Reply reply;
        Errc code;
        const char* text;
    };
    const Case cases[] = {
        {raw("this is not json"), Errc::parse, "is not JSON"},
        {raw("[1,2]"), Errc::parse, "is not a JSON object"},
        {raw(R"({"id": 999, "ok": true})"), Errc::mismatch, "has id 999, expected 1"},
        {answer({{"value", 1}}), Errc::parse, "has no boolean \"ok\""},
        {answer({{"ok", true}, {"value", "12"}}), Errc::parse, "\"value\" is not a u32"},
        {answer({{"ok", true}, {"value", 0x100000000ull}}), Errc::parse, "\"value\" is not a u32"},
    };
    for (const auto& c : cases) {
        FakeDaemon daemon({c.reply});
        auto client = ControlClient::connect(daemon.path(), 2000ms);
        REQUIRE(client);
        auto result = (*client)->readRegister("sysid", 0);
        REQUIRE_FALSE(result);
        INFO(result.error().message());
        CHECK(result.error().code() == c.code);
        CHECK(result.error().message().find(c.text) != std::string::npos);
    }
}

TEST_CASE("a daemon that hangs up or stays silent is reported, not waited on forever", "[diag]")
{
    {
        FakeDaemon daemon({[](const json&) -> std::optional<std::string> { return std::nullopt; }});
        auto client = ControlClient::connect(daemon.path(), 2000ms);
        REQUIRE(client);
        auto result = (*client)->request("status");
        REQUIRE_FALSE(result);
        CHECK(result.error().code() == Errc::device_gone);
    }
    {
        // Accepts and reads but never answers.
        FakeDaemon daemon({});
        auto client = ControlClient::connect(daemon.path(), 100ms);
        REQUIRE(client);
        auto result = (*client)->request("status");
        REQUIRE_FALSE(result);
        CHECK(result.error().code() == Errc::timeout);
        CHECK(result.error().message().find("no reply within 100 ms") != std::string::npos);
    }
}

TEST_CASE("connecting to a socket nobody serves names the path and the daemon flag", "[diag]")
{
    auto client = ControlClient::connect("/nonexistent/camhead.sock", 100ms);
    REQUIRE_FALSE(client);
    CHECK(client.error().code() == Errc::not_found);
    CHECK(client.error().message().find("camheadd running with --control /nonexistent/camhead.sock") !=
          std::string::npos);
}
