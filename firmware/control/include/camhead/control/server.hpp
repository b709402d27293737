// The control socket server: JSON-lines requests on a Unix stream socket, polled between frames.
#pragma once

#include "camhead/hal/result.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace camhead::control {

using Json = nlohmann::json;

// Answers one request (a JSON object with a string "cmd"): the result
// fields of the reply, or an error whose message goes into "error".
using Handler = std::function<Result<Json>(const std::string& cmd, const Json& request)>;

struct ServerLimits {
    std::size_t maxLine = 65536;        // longer request lines get "line too long"
    std::size_t maxClients = 32;        // more are answered with an error and closed
    std::size_t maxPendingOutput = 1 << 20; // a client whose unread replies exceed this is dropped
};

// One request line (without its newline) to one reply line (without newline),
// per docs protocol: {"id": echo, "ok": true, ...} or {"id", "ok": false, "error"}.
std::string answerLine(std::string_view line, const Handler& handler);

// Listens on a Unix socket (mode 0660; a stale socket at the path is removed,
// any other file there is refused). Every socket is non-blocking: poll()
// accepts, reads, answers and writes what each client takes, and returns
// after at most `timeout`.
class Server {
public:
    static Result<std::unique_ptr<Server>> listen(const std::string& path, Handler handler, ServerLimits limits = {});
    ~Server(); // closes every client and removes the socket file
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    Status poll(std::chrono::milliseconds timeout);

    const std::string& path() const { return path_; }
    std::size_t clients() const { return clients_.size(); }
    // Clients dropped because they did not read their replies, or refused (too many).
    std::uint64_t droppedSlow() const { return droppedSlow_; }
    std::uint64_t refusedFull() const { return refusedFull_; }
    std::uint64_t requests() const { return requests_; }

private:
    struct Client {
        int fd = -1;
        std::string in;
        std::string out;
        bool discarding = false; // inside a too-long line, dropping up to its newline
        bool closing = false;
    };
    Server(std::string path, int fd, Handler handler, ServerLimits limits);
    void accept();
    void readFrom(Client& client);
    void writeTo(Client& client);
    void reply(Client& client, const std::string& line);

    std::string path_;
    int fd_ = -1;
    Handler handler_;
    ServerLimits limits_;
    std::vector<Client> clients_;
    std::uint64_t droppedSlow_ = 0;
    std::uint64_t refusedFull_ = 0;
    std::uint64_t requests_ = 0;
};

} // namespace camhead::control
