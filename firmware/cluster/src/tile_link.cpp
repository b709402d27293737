// The tile link's framing, endpoints and sockets (docs/tile-link.md).
#include "camhead/cluster/tile_link.hpp"

#include "camhead/base/crc32.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace camhead::cluster {

namespace {

template <typename T>
void put(std::uint8_t* out, T value)
{
    for (std::size_t i = 0; i < sizeof(T); ++i)
        out[i] = static_cast<std::uint8_t>(std::uint64_t(value) >> (8 * i));
}

template <typename T>
T get(const std::uint8_t* in)
{
    std::uint64_t value = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
        value |= std::uint64_t(in[i]) << (8 * i);
    return static_cast<T>(value);
}

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

} // namespace

const char* kindName(Kind kind)
{
    switch (kind) {
    case Kind::hello: return "hello";
    case Kind::sync: return "sync";
    case Kind::owned: return "owned";
    case Kind::partials: return "partials";
    case Kind::ack: return "ack";
    case Kind::bye: return "bye";
    case Kind::stats: return "stats";
    case Kind::exposure: return "exposure";
    }
    return "unknown";
}

std::vector<std::uint8_t> encodeMessage(Header header, std::span<const std::uint8_t> payload)
{
    std::vector<std::uint8_t> out(kHeaderBytes + payload.size());
    header.payloadBytes = static_cast<std::uint32_t>(payload.size());
    header.payloadCrc = crc32(payload);
    put(out.data(), kMagic);
    put(out.data() + 4, header.version);
    put(out.data() + 6, std::uint16_t(header.kind));
    put(out.data() + 8, header.board);
    put(out.data() + 10, header.boards);
    put(out.data() + 12, header.frame);
    put(out.data() + 20, header.timestampNs);
    put(out.data() + 28, header.payloadBytes);
    put(out.data() + 32, header.payloadCrc);
    put(out.data() + 36, crc32(std::span<const std::uint8_t>(out.data(), 36)));
    if (!payload.empty())
        std::memcpy(out.data() + kHeaderBytes, payload.data(), payload.size());
    return out;
}

std::uint32_t encodePtpOffset(std::int64_t offsetNs)
{
    const std::uint64_t magnitude = offsetNs < 0 ? std::uint64_t(0) - std::uint64_t(offsetNs) : std::uint64_t(offsetNs);
    return kPtpOffsetValid | std::uint32_t(std::min<std::uint64_t>(magnitude, 0x7fffffffu));
}

std::vector<std::uint8_t> encodeHello(const Hello& hello)
{
    std::vector<std::uint8_t> out(hello.flags ? kHelloFlagsBytes : kHelloBytes, 0);
    if (hello.flags)
        put(out.data() + 24, hello.flags);
    put(out.data(), hello.calibrationHash);
    put(out.data() + 8, hello.lutEntriesCrc);
    put(out.data() + 12, hello.ptpOffset);
    put(out.data() + 16, hello.framePeriodNs);
    return out;
}

Hello decodeHello(std::span<const std::uint8_t> bytes)
{
    Hello hello;
    if (bytes.size() < kHelloBytes)
        return hello;
    if (bytes.size() >= kHelloFlagsBytes)
        hello.flags = get<std::uint32_t>(bytes.data() + 24);
    hello.calibrationHash = get<std::uint64_t>(bytes.data());
    hello.lutEntriesCrc = get<std::uint32_t>(bytes.data() + 8);
    hello.ptpOffset = get<std::uint32_t>(bytes.data() + 12);
    hello.framePeriodNs = get<std::uint64_t>(bytes.data() + 16);
    return hello;
}

Result<Header> decodeHeader(std::span<const std::uint8_t, kHeaderBytes> bytes)
{
    const std::uint8_t* in = bytes.data();
    if (const auto magic = get<std::uint32_t>(in); magic != kMagic) {
        char text[16];
        std::snprintf(text, sizeof text, "0x%08x", magic);
        return fail(Errc::invalid_argument, std::string("bad magic ") + text + " (not a tile-link message)");
    }
    if (const auto crc = get<std::uint32_t>(in + 36); crc != crc32(std::span<const std::uint8_t>(in, 36)))
        return fail(Errc::invalid_argument, "header CRC mismatch");
    Header header;
    header.version = get<std::uint16_t>(in + 4);
    if (header.version < kMinVersion || header.version > kVersion)
        return fail(Errc::invalid_argument, "protocol version " + std::to_string(header.version) + ", this end speaks " +
                                                std::to_string(kMinVersion) + ".." + std::to_string(kVersion));
    const auto kind = get<std::uint16_t>(in + 6);
    if (kind < std::uint16_t(Kind::hello) || kind > std::uint16_t(Kind::exposure))
        return fail(Errc::invalid_argument, "unknown message kind " + std::to_string(kind));
    header.kind = Kind(kind);
    if (header.version < 2 && (header.kind == Kind::stats || header.kind == Kind::exposure))
        return fail(Errc::invalid_argument, std::string("a ") + kindName(header.kind) +
                                                " message in protocol version 1 (it came with version 2)");
    header.board = get<std::uint16_t>(in + 8);
    header.boards = get<std::uint16_t>(in + 10);
    header.frame = get<std::uint64_t>(in + 12);
    header.timestampNs = get<std::uint64_t>(in + 20);
    header.payloadBytes = get<std::uint32_t>(in + 28);
    header.payloadCrc = get<std::uint32_t>(in + 32);
    return header;
}

Status checkPayload(const Header& header, std::span<const std::uint8_t> payload)
{
    if (payload.size() != header.payloadBytes)
        return fail(Errc::invalid_argument, "payload of " + std::to_string(payload.size()) + " bytes, header says " +
                                                std::to_string(header.payloadBytes));
    if (crc32(payload) != header.payloadCrc)
        return fail(Errc::invalid_argument, std::string(kindName(header.kind)) + " payload CRC mismatch (frame " +
                                                std::to_string(header.frame) + ")");
    return ok();
}

namespace {

void putDouble(std::uint8_t* out, double value) { put(out, std::bit_cast<std::uint64_t>(value)); }
double getDouble(const std::uint8_t* in) { return std::bit_cast<double>(get<std::uint64_t>(in)); }

bool inRange(double value, double low, double high) { return std::isfinite(value) && value >= low && value <= high; }

Status sizeFor(const char* kind, std::size_t got, std::size_t head, std::size_t each, std::size_t cameras)
{
    if (got == head + each * cameras)
        return ok();
    return fail(Errc::invalid_argument, std::string(kind) + " payload of " + std::to_string(got) + " bytes, expected " +
                                            std::to_string(head + each * cameras) + " for " +
                                            std::to_string(cameras) + " cameras");
}

} // namespace

std::vector<std::uint8_t> encodeStats(const StatsReport& report)
{
    std::vector<std::uint8_t> out(kStatsHeadBytes + kCameraStatsBytes * report.cameras.size(), 0);
    put(out.data(), report.controlDelay);
    put(out.data() + 4, std::uint32_t(report.cameras.size()));
    std::uint8_t* p = out.data() + kStatsHeadBytes;
    for (const auto& c : report.cameras) {
        p[0] = std::uint8_t((c.up ? 1 : 0) | (c.valid ? 2 : 0));
        putDouble(p + 4, c.mean);
        put(p + 12, c.clipHigh);
        put(p + 16, c.clipLow);
        for (std::size_t b = 0; b < c.histogram.size(); ++b)
            put(p + 20 + 4 * b, c.histogram[b]);
        putDouble(p + 276, c.exposureUs);
        putDouble(p + 284, c.gain);
        p += kCameraStatsBytes;
    }
    return out;
}

Result<StatsReport> decodeStats(std::span<const std::uint8_t> payload, std::size_t cameras)
{
    if (auto s = sizeFor("stats", payload.size(), kStatsHeadBytes, kCameraStatsBytes, cameras); !s)
        return fail(s.error());
    StatsReport report;
    report.controlDelay = get<std::uint32_t>(payload.data());
    if (report.controlDelay > kMaxControlDelay)
        return fail(Errc::invalid_argument, "stats: control delay " + std::to_string(report.controlDelay) +
                                                " frames, at most " + std::to_string(kMaxControlDelay));
    if (const auto n = get<std::uint32_t>(payload.data() + 4); n != cameras)
        return fail(Errc::invalid_argument, "stats of " + std::to_string(n) + " cameras, the board has " +
                                                std::to_string(cameras));
    const std::uint8_t* p = payload.data() + kStatsHeadBytes;
    for (std::size_t i = 0; i < cameras; ++i, p += kCameraStatsBytes) {
        const std::string which = "stats: camera " + std::to_string(i) + ": ";
        if (p[0] > 3 || p[1] || p[2] || p[3])
            return fail(Errc::invalid_argument, which + "bad flags");
        CameraStats c;
        c.up = p[0] & 1;
        c.valid = (p[0] & 2) != 0;
        if (c.valid && !c.up)
            return fail(Errc::invalid_argument, which + "statistics of a camera that is down");
        c.mean = getDouble(p + 4);
        c.clipHigh = get<std::uint32_t>(p + 12);
        c.clipLow = get<std::uint32_t>(p + 16);
        for (std::size_t b = 0; b < c.histogram.size(); ++b)
            c.histogram[b] = get<std::uint32_t>(p + 20 + 4 * b);
        c.exposureUs = getDouble(p + 276);
        c.gain = getDouble(p + 284);
        if (!inRange(c.mean, 0, 1023))
            return fail(Errc::invalid_argument, which + "mean code " + std::to_string(c.mean) + " is not in 0..1023");
        if (!inRange(c.exposureUs, 0, kMaxCommandExposureUs) || !inRange(c.gain, 0, kMaxCommandGain))
            return fail(Errc::invalid_argument, which + "exposure " + std::to_string(c.exposureUs) + " us, gain " +
                                                    std::to_string(c.gain) + ": out of range");
        report.cameras.push_back(c);
    }
    return report;
}

std::vector<std::uint8_t> encodeExposure(std::span<const ExposureCommand> cameras)
{
    std::vector<std::uint8_t> out(kExposureHeadBytes + kExposureCameraBytes * cameras.size(), 0);
    put(out.data(), std::uint32_t(cameras.size()));
    for (std::size_t i = 0; i < cameras.size(); ++i) {
        putDouble(out.data() + kExposureHeadBytes + kExposureCameraBytes * i, cameras[i].exposureUs);
        putDouble(out.data() + kExposureHeadBytes + kExposureCameraBytes * i + 8, cameras[i].gain);
    }
    return out;
}

Result<std::vector<ExposureCommand>> decodeExposure(std::span<const std::uint8_t> payload, std::size_t cameras)
{
    if (auto s = sizeFor("exposure", payload.size(), kExposureHeadBytes, kExposureCameraBytes, cameras); !s)
        return fail(s.error());
    if (const auto n = get<std::uint32_t>(payload.data()); n != cameras)
        return fail(Errc::invalid_argument, "exposure for " + std::to_string(n) + " cameras, the board has " +
                                                std::to_string(cameras));
    if (get<std::uint32_t>(payload.data() + 4) != 0)
        return fail(Errc::invalid_argument, "exposure: reserved bytes not zero");
    std::vector<ExposureCommand> out;
    for (std::size_t i = 0; i < cameras; ++i) {
        const std::uint8_t* p = payload.data() + kExposureHeadBytes + kExposureCameraBytes * i;
        ExposureCommand c{getDouble(p), getDouble(p + 8)};
        if (!inRange(c.exposureUs, 0, kMaxCommandExposureUs) || c.exposureUs <= 0 ||
            !inRange(c.gain, 0, kMaxCommandGain) || c.gain <= 0)
            return fail(Errc::invalid_argument, "exposure: camera " + std::to_string(i) + ": " +
                                                    std::to_string(c.exposureUs) + " us, gain " +
                                                    std::to_string(c.gain) + ": out of range");
        out.push_back(c);
    }
    return out;
}

std::string Endpoint::text() const { return isUnix ? "unix:" + path : "tcp:" + host + ":" + std::to_string(port); }

Result<Endpoint> parseEndpoint(const std::string& text)
{
    Endpoint e;
    if (text.rfind("unix:", 0) == 0) {
        e.path = text.substr(5);
        if (e.path.empty() || e.path.size() >= sizeof(sockaddr_un::sun_path))
            return fail(Errc::invalid_argument, "\"" + text + "\": a Unix socket path of 1.." +
                                                    std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " characters");
        return e;
    }
    if (text.rfind("tcp:", 0) == 0) {
        const auto colon = text.rfind(':');
        e.isUnix = false;
        e.host = text.substr(4, colon - 4);
        const std::string port = text.substr(colon + 1);
        char* end = nullptr;
        const long value = colon > 4 ? std::strtol(port.c_str(), &end, 10) : -1;
        if (e.host == "localhost")
            e.host = "127.0.0.1";
        in_addr address{};
        if (colon <= 4 || port.empty() || *end != '\0' || value < 1 || value > 65535 ||
            inet_pton(AF_INET, e.host.c_str(), &address) != 1)
            return fail(Errc::invalid_argument, "\"" + text + "\": expected tcp:IPV4:PORT (port 1..65535)");
        e.port = int(value);
        return e;
    }
    return fail(Errc::invalid_argument, "\"" + text + "\" is not an endpoint (unix:PATH or tcp:HOST:PORT)");
}

Socket::~Socket() { close(); }

Socket& Socket::operator=(Socket&& other) noexcept
{
    if (this != &other) {
        close();
        fd_ = other.fd_;
        other.fd_ = -1;
    }
    return *this;
}

void Socket::close()
{
    if (fd_ >= 0)
        ::close(fd_);
    fd_ = -1;
}

Status Socket::sendAll(std::span<const std::uint8_t> bytes)
{
    std::size_t done = 0;
    auto progress = std::chrono::steady_clock::now();
    while (done < bytes.size()) {
        const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            // The socket's send timeout (kSendStallMs, set when it was made) passed without
            // progress: a peer that does not read is a dead link, not a reason to hang.
            if (std::chrono::steady_clock::now() - progress > std::chrono::milliseconds(kSendStallMs))
                return fail(Errc::timeout, "send: the peer has read nothing for " + std::to_string(kSendStallMs) +
                                               " ms");
            pollfd p{fd_, POLLOUT, 0};
            (void)::poll(&p, 1, 100);
            continue;
        }
        if (n <= 0)
            return fail(Errc::io, errnoText("send"));
        done += std::size_t(n);
        progress = std::chrono::steady_clock::now();
    }
    return ok();
}

bool Socket::readable(int timeoutMs) const
{
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, timeoutMs) > 0;
}

Status Socket::receiveAll(std::span<std::uint8_t> bytes, int timeoutMs)
{
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    std::size_t done = 0;
    while (done < bytes.size()) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0)
            return fail(Errc::timeout, "no message within " + std::to_string(timeoutMs) + " ms");
        if (!readable(int(left.count())))
            continue;
        const ssize_t n = ::recv(fd_, bytes.data() + done, bytes.size() - done, 0);
        if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK))
            continue;
        if (n == 0)
            return fail(Errc::io, "the peer closed the link");
        if (n < 0)
            return fail(Errc::io, errnoText("recv"));
        done += std::size_t(n);
    }
    return ok();
}

Result<std::pair<Header, std::vector<std::uint8_t>>> Socket::receiveMessage(int timeoutMs, std::uint32_t maxPayload)
{
    std::array<std::uint8_t, kHeaderBytes> raw{};
    if (auto s = receiveAll(raw, timeoutMs); !s)
        return fail(s.error());
    auto header = decodeHeader(raw);
    if (!header)
        return fail(header.error());
    if (header->payloadBytes > maxPayload)
        return fail(Errc::invalid_argument, std::string(kindName(header->kind)) + " payload of " +
                                                std::to_string(header->payloadBytes) + " bytes, at most " +
                                                std::to_string(maxPayload) + " expected");
    std::vector<std::uint8_t> payload(header->payloadBytes);
    if (auto s = receiveAll(payload, timeoutMs); !s)
        return fail(s.error());
    if (auto s = checkPayload(*header, payload); !s)
        return fail(s.error());
    return std::pair{*header, std::move(payload)};
}

namespace {

struct Address {
    sockaddr_storage storage{};
    socklen_t size = 0;
    int family = AF_UNIX;
};

Address addressOf(const Endpoint& e)
{
    Address a;
    if (e.isUnix) {
        auto* un = reinterpret_cast<sockaddr_un*>(&a.storage);
        un->sun_family = AF_UNIX;
        std::memcpy(un->sun_path, e.path.c_str(), e.path.size() + 1);
        a.size = sizeof(sockaddr_un);
        a.family = AF_UNIX;
    } else {
        auto* in = reinterpret_cast<sockaddr_in*>(&a.storage);
        in->sin_family = AF_INET;
        in->sin_port = htons(std::uint16_t(e.port));
        inet_pton(AF_INET, e.host.c_str(), &in->sin_addr);
        a.size = sizeof(sockaddr_in);
        a.family = AF_INET;
    }
    return a;
}

// A blocking send returns after this long without progress (EAGAIN), so sendAll can give up.
void sendTimeout(int fd)
{
    timeval t{};
    t.tv_sec = 1;
    (void)::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &t, sizeof t);
}

void noDelay(int fd, int family)
{
    if (family == AF_INET) {
        int one = 1;
        (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    }
}

} // namespace

Result<Socket> connectTo(const Endpoint& endpoint)
{
    const Address a = addressOf(endpoint);
    Socket s(::socket(a.family, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!s.open())
        return fail(Errc::io, errnoText("socket"));
    if (::connect(s.fd(), reinterpret_cast<const sockaddr*>(&a.storage), a.size) != 0)
        return fail(Errc::io, errnoText("connect to " + endpoint.text()));
    noDelay(s.fd(), a.family);
    sendTimeout(s.fd());
    return s;
}

Result<Socket> listenOn(const Endpoint& endpoint)
{
    const Address a = addressOf(endpoint);
    Socket s(::socket(a.family, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!s.open())
        return fail(Errc::io, errnoText("socket"));
    if (endpoint.isUnix) {
        // Only a stale socket is replaced: not a file of another kind, not a live listener.
        struct stat st{};
        if (::lstat(endpoint.path.c_str(), &st) == 0) {
            if (!S_ISSOCK(st.st_mode))
                return fail(Errc::refused, endpoint.text() + ": the path exists and is not a socket; not replaced");
            Socket probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
            if (probe.open() && ::connect(probe.fd(), reinterpret_cast<const sockaddr*>(&a.storage), a.size) == 0)
                return fail(Errc::busy, endpoint.text() + ": another process listens there");
            (void)::unlink(endpoint.path.c_str());
        }
    }
    int one = 1;
    (void)::setsockopt(s.fd(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(s.fd(), reinterpret_cast<const sockaddr*>(&a.storage), a.size) != 0)
        return fail(Errc::io, errnoText("bind " + endpoint.text()));
    if (::listen(s.fd(), 64) != 0)
        return fail(Errc::io, errnoText("listen on " + endpoint.text()));
    return s;
}

Result<Socket> acceptFrom(const Socket& listener)
{
    const int fd = ::accept4(listener.fd(), nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0)
        return fail(Errc::io, errnoText("accept"));
    int one = 1;
    (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one); // fails harmlessly on a Unix socket
    sendTimeout(fd);
    return Socket(fd);
}

std::uint64_t tileBytesPerFrame(std::uint64_t ownedPixels, std::uint64_t borderPixels)
{
    return 2 * kHeaderBytes + 3 * ownedPixels + 24 * borderPixels;
}

std::string bandwidthText(double need, double budget)
{
    char text[96];
    std::snprintf(text, sizeof text, "need %.3f MB/s of %.3f MB/s", need / 1e6, budget / 1e6);
    return text;
}

} // namespace camhead::cluster
