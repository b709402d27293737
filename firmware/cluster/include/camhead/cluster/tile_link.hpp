// The tile link (issue #22 items 3-5, docs/tile-link.md): the framed protocol cluster boards
// send their share of each panorama over to the concentrator, standing in for the PL serial
// link (Aurora-style) on a stream socket (TCP on loopback or a Unix socket), with the link's
// modelled bandwidth. Every field a peer sends is checked before its payload is read.
#pragma once

#include "camhead/base/result.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace camhead::cluster {

inline constexpr std::uint32_t kMagic = 0x4C544843; // "CHTL" little-endian
// Version 2 added the stats and exposure kinds (exposure control across boards); a version-1
// peer is still served (every message to it carries version 1; it sends neither new kind).
inline constexpr std::uint16_t kVersion = 2;
inline constexpr std::uint16_t kMinVersion = 1;
inline constexpr std::size_t kHeaderBytes = 40;
// Socket::sendAll gives up (Errc::timeout) when the peer has read nothing for this long.
inline constexpr int kSendStallMs = 5000;

enum class Kind : std::uint16_t {
    hello = 1,    // cluster -> concentrator, frame 0: who it is and which partition it runs
    sync = 2,     // concentrator -> cluster, frame = the first frame number the cluster uses
    owned = 3,    // cluster -> concentrator: RGB888 codes of the interior pixels it owns
    partials = 4, // cluster -> concentrator: partial records of its border pixels
    ack = 5,      // concentrator -> cluster: every frame up to `frame` is done (the credit)
    bye = 6,      // cluster -> concentrator: its stream ends after `frame` (not a loss)
    stats = 7,    // cluster -> concentrator (v2): its cameras' exposure statistics of `frame`
    exposure = 8, // concentrator -> cluster (v2): its cameras' exposure and gain from `frame` on
};
const char* kindName(Kind kind);

struct Header {
    std::uint16_t version = kVersion;
    Kind kind = Kind::hello;
    std::uint16_t board = 0;  // cluster board index in the partition (the concentrator's: 0xffff)
    std::uint16_t boards = 0; // boards in the partition, as the sender knows it
    std::uint64_t frame = 0;
    std::uint64_t timestampNs = 0; // the sender's frame time: PTP time when its offset is good, else its own clock
    std::uint32_t payloadBytes = 0;
    std::uint32_t payloadCrc = 0; // CRC32 of the payload
};

// What a hello carries (24 bytes): the partition the cluster runs (its calibration hash and its
// board LUT's entries CRC, as the manifest records them) and its frame period.
struct Hello {
    std::uint64_t calibrationHash = 0;
    std::uint32_t lutEntriesCrc = 0;
    // The cluster's PTP offset when it said hello: 0 without PTP (or unread), else
    // kPtpOffsetValid | min(|master_offset| ns, 0x7fffffff). The concentrator reports one beyond
    // its bound (ConcentratorConfig::ptpMaxOffsetNs); it does not refuse it.
    std::uint32_t ptpOffset = 0;
    std::uint64_t framePeriodNs = 0;
    // Version 2: kHelloSendsStats when the cluster sends its cameras' statistics (exposure
    // control across boards); the concentrator waits for those clusters' stats only. Non-zero
    // flags make the hello 32 bytes (the flags, 4 zero bytes); without them it is version 1's 24.
    std::uint32_t flags = 0;
};
inline constexpr std::size_t kHelloBytes = 24;
inline constexpr std::size_t kHelloFlagsBytes = 32;
inline constexpr std::uint32_t kHelloSendsStats = 1;
inline constexpr std::uint32_t kPtpOffsetValid = 0x80000000u;
std::uint32_t encodePtpOffset(std::int64_t offsetNs);
// What a sync carries (8 bytes): the credit window (frames a cluster may send ahead of the
// last ack), then 4 reserved bytes.
inline constexpr std::size_t kSyncBytes = 8;

// --- Exposure control across boards (version 2) ---
// One camera's statistics as a cluster's exposure controller sees them after a frame (the
// pipeline's CameraFrameStats without its slot and frame counters).
struct CameraStats {
    bool up = false;    // false: the camera is down (every other field zero)
    bool valid = false; // the statistics could be read
    double mean = 0;    // mean code, 0..1023
    std::uint32_t clipHigh = 0, clipLow = 0;
    std::array<std::uint32_t, 64> histogram{};
    double exposureUs = 0, gain = 0; // what the frame was taken with
    bool operator==(const CameraStats&) const = default;
};
// A stats payload: u32 control delay (frames, 0..16), u32 cameras, then per camera 292 bytes:
// u8 flags (bit 0 up, bit 1 valid), 3 zero bytes, f64 mean, u32 clip high, u32 clip low,
// 64 x u32 histogram, f64 exposure us, f64 gain.
inline constexpr std::size_t kStatsHeadBytes = 8;
inline constexpr std::size_t kCameraStatsBytes = 292;
inline constexpr std::uint32_t kMaxControlDelay = 16;
struct StatsReport {
    std::uint32_t controlDelay = 0;
    std::vector<CameraStats> cameras;
};
std::vector<std::uint8_t> encodeStats(const StatsReport& report);
// Checked: the size for `cameras` cameras, flags, zero bytes, finite values in range.
Result<StatsReport> decodeStats(std::span<const std::uint8_t> payload, std::size_t cameras);

// A camera's exposure as the concentrator commands it.
struct ExposureCommand {
    double exposureUs = 0;
    double gain = 1;
    bool operator==(const ExposureCommand&) const = default;
};
// An exposure payload: u32 cameras, 4 zero bytes, per camera f64 exposure us, f64 gain.
inline constexpr std::size_t kExposureHeadBytes = 8;
inline constexpr std::size_t kExposureCameraBytes = 16;
inline constexpr double kMaxCommandExposureUs = 10'000'000; // as --ae fixed:US (10 s)
inline constexpr double kMaxCommandGain = 1024;
std::vector<std::uint8_t> encodeExposure(std::span<const ExposureCommand> cameras);
// Checked: the size for `cameras` cameras, zero bytes, exposures in (0, 10 s], gains in (0, 1024].
Result<std::vector<ExposureCommand>> decodeExposure(std::span<const std::uint8_t> payload, std::size_t cameras);

// The header (with magic and its own CRC) followed by the payload.
std::vector<std::uint8_t> encodeMessage(Header header, std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> encodeHello(const Hello& hello);
// 24 bytes, or 32 (version 2, with flags); the receiver checks the size and the flags.
Hello decodeHello(std::span<const std::uint8_t> bytes);

// The 40 header bytes, checked: magic, version (kMinVersion..kVersion), header CRC, a known
// kind (stats and exposure only in version 2). Sizes, boards and
// frames are the receiver's to judge (it knows what it expects); the payload CRC is checked by
// checkPayload once the payload is in.
Result<Header> decodeHeader(std::span<const std::uint8_t, kHeaderBytes> bytes);
Status checkPayload(const Header& header, std::span<const std::uint8_t> payload);

// --- Endpoints and sockets ---
// "unix:PATH" or "tcp:HOST:PORT" (HOST a numeric IPv4 address or "localhost").
struct Endpoint {
    bool isUnix = true;
    std::string path; // unix
    std::string host; // tcp
    int port = 0;
    std::string text() const;
};
Result<Endpoint> parseEndpoint(const std::string& text);

// A connected stream socket, closed with the object.
class Socket {
public:
    Socket() = default;
    explicit Socket(int fd) : fd_(fd) {}
    ~Socket();
    Socket(Socket&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    Socket& operator=(Socket&& other) noexcept;
    Socket(const Socket&) = delete;
    Socket& operator=(const Socket&) = delete;
    int fd() const { return fd_; }
    bool open() const { return fd_ >= 0; }
    void close();
    // Every byte, or an error (the peer gone: Errc::io; a peer that reads nothing for
    // kSendStallMs: Errc::timeout).
    Status sendAll(std::span<const std::uint8_t> bytes);
    // Exactly bytes.size() bytes within `timeoutMs` (a whole message), or an error.
    Status receiveAll(std::span<std::uint8_t> bytes, int timeoutMs);
    // One message (header checked, payload of at most maxPayload bytes, its CRC checked).
    Result<std::pair<Header, std::vector<std::uint8_t>>> receiveMessage(int timeoutMs, std::uint32_t maxPayload);
    // True when a byte can be read now (or the peer closed).
    bool readable(int timeoutMs) const;

private:
    int fd_ = -1;
};

Result<Socket> connectTo(const Endpoint& endpoint);
// A listening socket (a stale Unix socket file is replaced).
Result<Socket> listenOn(const Endpoint& endpoint);
Result<Socket> acceptFrom(const Socket& listener);

// --- Modelled link bandwidth ---
// Bytes one cluster sends a frame: an owned and a partials message with their headers.
std::uint64_t tileBytesPerFrame(std::uint64_t ownedPixels, std::uint64_t borderPixels);
// "1.25e+09 B/s" style, with the link's budget: "need 123.4 MB/s of 125.0 MB/s".
std::string bandwidthText(double need, double budget);

} // namespace camhead::cluster
