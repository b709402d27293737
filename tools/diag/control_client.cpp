// Control-socket client: blocking writes, reads bounded by a timeout and the line limit.
#include "control_client.hpp"

#include <cerrno>
#include <cstring>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace camhead::diag {

namespace {

// One line of JSON; text the daemon or the command line carries may be any bytes.
std::string dumpLine(const nlohmann::json& value)
{
    return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

} // namespace

ControlClient::~ControlClient()
{
    if (fd_ >= 0)
        ::close(fd_);
}

Result<std::unique_ptr<ControlClient>> ControlClient::connect(const std::string& path,
                                                              std::chrono::milliseconds timeout)
{
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof address.sun_path)
        return fail(Errc::invalid_argument,
                    "control socket '" + path + "': path is empty or longer than " +
                        std::to_string(sizeof address.sun_path - 1) + " bytes");
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return fail(Errc::io, "control socket " + path + ": socket: " + std::strerror(errno));
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        const int error = errno;
        ::close(fd);
        return fail(error == ENOENT || error == ECONNREFUSED ? Errc::not_found : Errc::io,
                    "control socket " + path + ": cannot connect: " + std::strerror(error) +
                        " (is camheadd running with --control " + path + "?)");
    }
    return std::unique_ptr<ControlClient>(new ControlClient(fd, path, timeout));
}

Status ControlClient::sendLine(const std::string& line)
{
    std::size_t done = 0;
    while (done < line.size()) {
        const ssize_t n = ::send(fd_, line.data() + done, line.size() - done, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            return fail(Errc::device_gone, "control socket " + path_ + ": send: " +
                                               std::strerror(errno));
        done += std::size_t(n);
    }
    return ok();
}

Result<std::string> ControlClient::readLine()
{
    for (;;) {
        if (auto newline = buffer_.find('\n'); newline != std::string::npos) {
            std::string line = buffer_.substr(0, newline);
            buffer_.erase(0, newline + 1);
            return line;
        }
        if (buffer_.size() > maxLine)
            return fail(Errc::parse, "control socket " + path_ + ": reply line longer than " +
                                         std::to_string(maxLine) + " bytes");
        pollfd pfd{fd_, POLLIN, 0};
        const int ready = ::poll(&pfd, 1, int(timeout_.count()));
        if (ready < 0 && errno == EINTR)
            continue;
        if (ready == 0)
            return fail(Errc::timeout, "control socket " + path_ + ": no reply within " +
                                           std::to_string(timeout_.count()) + " ms");
        char chunk[4096];
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            return fail(Errc::io, "control socket " + path_ + ": recv: " + std::strerror(errno));
        if (n == 0)
            return fail(Errc::device_gone,
                        "control socket " + path_ + ": the daemon closed the connection");
        buffer_.append(chunk, std::size_t(n));
    }
}

Result<nlohmann::json> ControlClient::request(const std::string& cmd, const nlohmann::json& arguments)
{
    nlohmann::json message = arguments.is_object() ? arguments : nlohmann::json::object();
    const std::uint64_t id = nextId_++;
    message["id"] = id;
    message["cmd"] = cmd;
    if (auto s = sendLine(dumpLine(message) + "\n"); !s)
        return fail(s.error());
    auto line = readLine();
    if (!line)
        return fail(line.error());
    auto reply = nlohmann::json::parse(*line, nullptr, false);
    const std::string where = "control socket " + path_ + ": reply to " + cmd;
    if (reply.is_discarded())
        return fail(Errc::parse, where + " is not JSON: " + line->substr(0, 80));
    if (!reply.is_object())
        return fail(Errc::parse, where + " is not a JSON object");
    if (!reply.contains("id") || reply["id"] != id)
        return fail(Errc::mismatch, where + " has id " +
                                        (reply.contains("id") ? dumpLine(reply["id"]) : "none") +
                                        ", expected " + std::to_string(id));
    if (!reply.contains("ok") || !reply["ok"].is_boolean())
        return fail(Errc::parse, where + " has no boolean \"ok\"");
    if (!reply["ok"].get<bool>()) {
        const auto& error = reply.value("error", nlohmann::json());
        return fail(Errc::refused, "camheadd refused " + cmd + ": " +
                                       (error.is_string() ? error.get<std::string>()
                                                          : std::string("(no error message)")));
    }
    return reply;
}

namespace {

Result<std::uint32_t> valueOf(const nlohmann::json& reply, const std::string& cmd)
{
    const auto it = reply.find("value");
    if (it == reply.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() > 0xffffffffu)
        return fail(Errc::parse, "camheadd reply to " + cmd + ": \"value\" is not a u32");
    return std::uint32_t(it->get<std::uint64_t>());
}

} // namespace

Result<std::uint32_t> ControlClient::readRegister(const std::string& instance, std::uint32_t offset)
{
    auto reply = request("reg.read", {{"instance", instance}, {"offset", offset}});
    if (!reply)
        return fail(reply.error());
    return valueOf(*reply, "reg.read");
}

Result<std::uint32_t> ControlClient::writeRegister(const std::string& instance, std::uint32_t offset,
                                                   std::uint32_t value)
{
    auto reply = request("reg.write", {{"instance", instance}, {"offset", offset}, {"value", value}});
    if (!reply)
        return fail(reply.error());
    return valueOf(*reply, "reg.write");
}

} // namespace camhead::diag
