// JSON-lines control server on a non-blocking Unix stream socket.
#include "camhead/control/server.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

namespace camhead::control {

namespace {

Json errorReply(const Json& id, const std::string& message)
{
    return Json{{"id", id}, {"ok", false}, {"error", message}};
}

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

} // namespace

std::string answerLine(std::string_view line, const Handler& handler)
{
    Json request;
    try {
        request = Json::parse(line);
    } catch (const Json::parse_error& e) {
        return errorReply(nullptr, std::string("invalid JSON: ") + e.what()).dump();
    }
    if (!request.is_object())
        return errorReply(nullptr, std::string("request is a JSON ") + request.type_name() + ", not an object").dump();
    const Json id = request.contains("id") ? request["id"] : Json(nullptr);
    if (!request.contains("cmd"))
        return errorReply(id, "missing \"cmd\"").dump();
    if (!request["cmd"].is_string())
        return errorReply(id, std::string("\"cmd\" must be a string, got ") + request["cmd"].type_name()).dump();
    const std::string cmd = request["cmd"].get<std::string>();
    try {
        auto result = handler(cmd, request);
        if (!result)
            return errorReply(id, result.error().message()).dump();
        Json reply{{"id", id}, {"ok", true}};
        if (result->is_object())
            for (const auto& [key, value] : result->items())
                if (key != "id" && key != "ok")
                    reply[key] = value;
        return reply.dump(-1, ' ', false, Json::error_handler_t::replace);
    } catch (const std::exception& e) {
        return errorReply(id, cmd + ": " + e.what()).dump();
    }
}

Result<std::unique_ptr<Server>> Server::listen(const std::string& path, Handler handler, ServerLimits limits)
{
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof address.sun_path)
        return fail(Errc::invalid_argument, "control socket path '" + path + "' is empty or longer than " +
                                                std::to_string(sizeof address.sun_path - 1) + " bytes");
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    struct stat st{};
    if (::lstat(path.c_str(), &st) == 0) {
        if (!S_ISSOCK(st.st_mode))
            return fail(Errc::refused, "control socket " + path + ": a file that is not a socket is in the way");
        if (::unlink(path.c_str()) != 0)
            return fail(Errc::io, errnoText("control socket " + path + ": removing the stale socket"));
    }
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return fail(Errc::io, errnoText("control socket: socket()"));
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
        ::chmod(path.c_str(), 0660) != 0 || ::listen(fd, 64) != 0) {
        const std::string text = errnoText("control socket " + path);
        ::close(fd);
        ::unlink(path.c_str());
        return fail(Errc::io, text);
    }
    return std::unique_ptr<Server>(new Server(path, fd, std::move(handler), limits));
}

Server::Server(std::string path, int fd, Handler handler, ServerLimits limits)
    : path_(std::move(path)), fd_(fd), handler_(std::move(handler)), limits_(limits)
{
}

Server::~Server()
{
    for (auto& c : clients_)
        ::close(c.fd);
    ::close(fd_);
    ::unlink(path_.c_str());
}

void Server::accept()
{
    for (;;) {
        const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0)
            return; // EAGAIN: no more waiting; other errors: try next poll
        if (clients_.size() >= limits_.maxClients) {
            const std::string line =
                errorReply(nullptr, "too many clients (" + std::to_string(limits_.maxClients) + ")").dump() + "\n";
            (void)!::send(fd, line.data(), line.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
            ::close(fd);
            ++refusedFull_;
            continue;
        }
        clients_.push_back(Client{fd, {}, {}, false, false});
    }
}

void Server::reply(Client& client, const std::string& line)
{
    client.out += line;
    client.out += '\n';
    if (client.out.size() > limits_.maxPendingOutput) {
        client.closing = true; // does not read its replies
        ++droppedSlow_;
    }
}

void Server::readFrom(Client& client)
{
    char buffer[16384];
    for (int rounds = 0; rounds < 64 && !client.closing; ++rounds) {
        const ssize_t n = ::recv(client.fd, buffer, sizeof buffer, MSG_DONTWAIT);
        if (n == 0) {
            writeTo(client); // the peer shut its side: send what it can still take, then close
            client.closing = true;
            return;
        }
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
                client.closing = true;
            return;
        }
        std::string_view data(buffer, std::size_t(n));
        while (!data.empty() && !client.closing) {
            const auto newline = data.find('\n');
            if (client.discarding) {
                if (newline == std::string_view::npos)
                    break;
                client.discarding = false;
                data.remove_prefix(newline + 1);
                continue;
            }
            if (newline == std::string_view::npos) {
                client.in.append(data);
                if (client.in.size() > limits_.maxLine) {
                    client.in.clear();
                    client.discarding = true;
                    reply(client, errorReply(nullptr, "line too long (more than " + std::to_string(limits_.maxLine) +
                                                          " bytes)")
                                      .dump());
                }
                break;
            }
            client.in.append(data.substr(0, newline));
            data.remove_prefix(newline + 1);
            std::string line = std::move(client.in);
            client.in.clear();
            if (!line.empty() && line.back() == '\r')
                line.pop_back();
            if (line.size() > limits_.maxLine) {
                reply(client, errorReply(nullptr, "line too long (more than " + std::to_string(limits_.maxLine) +
                                                      " bytes)")
                                  .dump());
                continue;
            }
            if (line.find_first_not_of(" \t") == std::string::npos)
                continue; // blank lines are ignored
            ++requests_;
            reply(client, answerLine(line, handler_));
        }
    }
}

void Server::writeTo(Client& client)
{
    while (!client.out.empty()) {
        const ssize_t n = ::send(client.fd, client.out.data(), client.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
                client.closing = true;
            return;
        }
        client.out.erase(0, std::size_t(n));
    }
}

Status Server::poll(std::chrono::milliseconds timeout)
{
    std::vector<pollfd> fds;
    fds.push_back({fd_, POLLIN, 0});
    for (const auto& c : clients_)
        fds.push_back({c.fd, short(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
    const int ready = ::poll(fds.data(), fds.size(), int(timeout.count()));
    if (ready < 0) {
        if (errno == EINTR)
            return ok();
        return fail(Errc::io, errnoText("control socket " + path_ + ": poll"));
    }
    for (std::size_t i = 0; i < clients_.size(); ++i) {
        auto& c = clients_[i];
        const short revents = fds[i + 1].revents;
        if (revents & (POLLIN | POLLHUP | POLLERR))
            readFrom(c);
        if (!c.closing)
            writeTo(c);
    }
    for (std::size_t i = 0; i < clients_.size();) {
        if (clients_[i].closing) {
            ::close(clients_[i].fd);
            clients_.erase(clients_.begin() + std::ptrdiff_t(i));
        } else {
            ++i;
        }
    }
    if (fds[0].revents & POLLIN)
        accept();
    return ok();
}

} // namespace camhead::control
