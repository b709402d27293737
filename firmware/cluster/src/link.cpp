// The tile link's concentrator and cluster ends (docs/tile-link.md).
#include "camhead/cluster/link.hpp"

#include <cmath>

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <sys/socket.h>

namespace camhead::cluster {

namespace {

constexpr std::uint16_t kConcentratorId = 0xffff;

std::vector<std::uint8_t> syncPayload(std::uint64_t window)
{
    std::vector<std::uint8_t> out(kSyncBytes, 0);
    for (int i = 0; i < 4; ++i)
        out[std::size_t(i)] = static_cast<std::uint8_t>(window >> (8 * i));
    return out;
}

} // namespace

Result<std::unique_ptr<Concentrator>> Concentrator::start(const PartitionInfo& partition, lut::StitchParams params,
                                                          ConcentratorConfig config)
{
    auto listener = listenOn(config.listen);
    if (!listener)
        return fail(Error(listener.error()).context("tile link: "));
    return std::unique_ptr<Concentrator>(new Concentrator(partition, params, std::move(config), std::move(*listener)));
}

Concentrator::Concentrator(const PartitionInfo& partition, lut::StitchParams params, ConcentratorConfig config,
                           Socket listener)
    : partition_(partition), config_(std::move(config)), listener_(std::move(listener)),
      assembler_(partition, params, config_.lateFrames), need_(partition.boards.size(), 0.0),
      received_(partition.boards.size(), 0)
{
}

std::size_t Concentrator::peers() const
{
    return std::size_t(
        std::count_if(connections_.begin(), connections_.end(), [](const auto& c) { return c->socket.open(); }));
}

std::size_t Concentrator::connections() const
{
    return std::size_t(std::count_if(connections_.begin(), connections_.end(),
                                     [](const auto& c) { return c->socket.open() && c->board >= 0; }));
}

std::vector<std::pair<std::string, std::string>> Concentrator::takeEvents()
{
    auto out = std::exchange(events_, {});
    for (auto& e : assembler_.takeEvents())
        out.push_back(std::move(e));
    return out;
}

void Concentrator::drop(Connection& c, const std::string& why)
{
    if (!c.socket.open())
        return;
    events_.emplace_back("tile_link", (c.board >= 0 ? "cluster " + std::to_string(c.board) : std::string("a peer")) +
                                          ": " + why + ": connection dropped");
    c.socket.close();
    if (c.board >= 0)
        assembler_.leave(std::size_t(c.board));
}

std::size_t Concentrator::expectedPayload(const Connection& c, const Header& header) const
{
    if (header.kind == Kind::hello)
        // A second one on a connection is refused by handle(); version 2 may carry flags.
        return header.version >= 2 && header.payloadBytes == kHelloFlagsBytes ? kHelloFlagsBytes : kHelloBytes;
    if (c.board < 0)
        return 0;
    const auto& layout = partition_.boards[std::size_t(c.board)].layout;
    if (header.kind == Kind::owned)
        return layout.owned.size() * 3;
    if (header.kind == Kind::partials)
        return layout.border.size() * lut::kPartialRecordBytes;
    if (header.kind == Kind::stats)
        return kStatsHeadBytes + kCameraStatsBytes * partition_.boards[std::size_t(c.board)].cameras;
    return 0;
}

Status Concentrator::handle(Connection& c, const Header& header, std::span<const std::uint8_t> payload)
{
    if (header.kind == Kind::hello) {
        if (c.board >= 0)
            return fail(Errc::invalid_argument, "hello: this connection is already board " + std::to_string(c.board));
        const Hello hello = decodeHello(payload);
        if ((hello.flags & ~kHelloSendsStats) != 0 || (payload.size() == kHelloFlagsBytes && hello.flags == 0) ||
            (payload.size() == kHelloFlagsBytes && (payload[28] | payload[29] | payload[30] | payload[31]) != 0))
            return fail(Errc::invalid_argument, "hello: unknown flags or non-zero reserved bytes");
        if (auto s = checkHello(partition_, header, hello); !s)
            return s;
        const auto now = std::chrono::steady_clock::now();
        for (const auto& other : connections_) {
            if (other.get() == &c || !other->socket.open() || other->board != int(header.board))
                continue;
            // A slot is kept by a board that talks: one silent this long (a squatter that said
            // hello and nothing since, a hung board) goes to the new hello.
            const auto silentMs =
                std::chrono::duration_cast<std::chrono::milliseconds>(now - other->lastHeard).count();
            if (silentMs < config_.takeoverSilentMs)
                return fail(Errc::invalid_argument, "hello: board " + std::to_string(header.board) +
                                                        " is already connected");
            ++silentDropped_;
            drop(*other, "silent for " + std::to_string(silentMs) + " ms when a new hello for board " +
                             std::to_string(header.board) + " came: its slot goes to the new one");
        }
        const double need = double(partition_.tileBytes(header.board)) * 1e9 / double(hello.framePeriodNs);
        if (config_.bandwidthBytesPerS > 0 && need > config_.bandwidthBytesPerS)
            return fail(Errc::refused, "board " + std::to_string(header.board) + "'s tiles do not fit its link: " +
                                           bandwidthText(need, config_.bandwidthBytesPerS));
        if (config_.ptpMaxOffsetNs > 0 && (hello.ptpOffset & kPtpOffsetValid) &&
            double(hello.ptpOffset & ~kPtpOffsetValid) > config_.ptpMaxOffsetNs) {
            ++ptpBeyond_;
            events_.emplace_back("ptp", "cluster " + std::to_string(header.board) + ": PTP offset " +
                                            std::to_string(hello.ptpOffset & ~kPtpOffsetValid) +
                                            " ns at its hello, beyond the bound of " +
                                            std::to_string(std::llround(config_.ptpMaxOffsetNs)) +
                                            " ns: its timestamps are not to be trusted (the link is kept)");
        }
        c.board = header.board;
        c.version = header.version;
        c.sendsStats = (hello.flags & kHelloSendsStats) != 0;
        need_[header.board] = need;
        const bool starting = !assembler_.everyoneJoined();
        c.syncFrame = assembler_.join(header.board);
        c.acked = assembler_.doneThrough();
        events_.emplace_back("tile_link", "cluster " + std::to_string(header.board) + " said hello, frame " +
                                              std::to_string(c.syncFrame) + ", link " +
                                              bandwidthText(need, config_.bandwidthBytesPerS));
        if (!starting)
            return sendSync(c); // a cluster coming back: at once
        if (!assembler_.everyoneJoined())
            return ok();
        for (auto& other : connections_) { // the last hello of the start: every cluster goes
            if (other.get() == &c || !other->socket.open() || other->board < 0 || other->syncFrame == 0)
                continue;
            if (auto s = sendSync(*other); !s)
                drop(*other, s.error().message());
        }
        return sendSync(c);
        return ok();
    }
    if (c.board < 0)
        return fail(Errc::invalid_argument, std::string("a ") + kindName(header.kind) + " before its hello");
    if (header.kind == Kind::bye && header.board == c.board) {
        events_.emplace_back("tile_link", "cluster " + std::to_string(c.board) + " ended its stream after frame " +
                                              std::to_string(header.frame));
        assembler_.end(std::size_t(c.board));
        c.board = -1; // closed below without a loss
        c.socket.close();
        return ok();
    }
    if (header.board != c.board || header.boards != partition_.boards.size())
        return fail(Errc::invalid_argument, "a message of board " + std::to_string(header.board) + " of " +
                                                std::to_string(header.boards) + " on cluster " +
                                                std::to_string(c.board) + "'s link");
    if (header.kind == Kind::stats)
        return acceptStats(c, header, payload);
    if (header.kind == Kind::owned)
        ++received_[std::size_t(c.board)];
    return assembler_.accept(std::size_t(c.board), header, payload);
}

Status Concentrator::sendSync(Connection& c)
{
    Header sync;
    sync.kind = Kind::sync;
    sync.board = kConcentratorId;
    sync.boards = std::uint16_t(partition_.boards.size());
    sync.frame = c.syncFrame;
    sync.version = c.version;
    c.syncFrame = 0;
    c.synced = true;
    c.lastAck = std::chrono::steady_clock::now();
    // The credit: lateFrames frames ahead of the last ack, so a cluster that is slow but alive
    // is never lateFrames behind the others (lockstep); a hung one is judged in wall time.
    return c.socket.sendAll(encodeMessage(sync, syncPayload(config_.lateFrames)));
}

void Concentrator::readFrom(Connection& c)
{
    std::uint8_t chunk[65536];
    for (;;) {
        if (!c.socket.open())
            return;
        const ssize_t n = ::recv(c.socket.fd(), chunk, sizeof chunk, MSG_DONTWAIT);
        if (n == 0) {
            drop(c, "link closed");
            return;
        }
        if (n < 0) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
                drop(c, "link error");
            break;
        }
        c.buffer.insert(c.buffer.end(), chunk, chunk + n);
        c.lastHeard = std::chrono::steady_clock::now();
        if (std::size_t(n) < sizeof chunk)
            break;
    }
    while (c.socket.open() && c.buffer.size() >= kHeaderBytes) {
        auto header = decodeHeader(std::span<const std::uint8_t, kHeaderBytes>(c.buffer.data(), kHeaderBytes));
        if (!header) {
            ++rejected_;
            drop(c, header.error().message());
            return;
        }
        // The size is judged before the payload is waited for: a peer cannot make us hold more.
        const std::size_t want = expectedPayload(c, *header);
        if (header->payloadBytes != want) {
            ++rejected_;
            drop(c, std::string(kindName(header->kind)) + " of frame " + std::to_string(header->frame) + ": payload " +
                        std::to_string(header->payloadBytes) + " bytes, expected " + std::to_string(want));
            return;
        }
        if (c.buffer.size() < kHeaderBytes + want)
            return;
        const std::span<const std::uint8_t> payload(c.buffer.data() + kHeaderBytes, want);
        Status s = checkPayload(*header, payload);
        if (s)
            s = handle(c, *header, payload);
        if (!s) {
            ++rejected_;
            drop(c, s.error().message());
            return;
        }
        c.buffer.erase(c.buffer.begin(), c.buffer.begin() + std::ptrdiff_t(kHeaderBytes + want));
    }
}

void Concentrator::poll(int timeoutMs)
{
    std::vector<pollfd> fds{{listener_.fd(), POLLIN, 0}};
    for (const auto& c : connections_)
        fds.push_back({c->socket.fd(), POLLIN, 0});
    if (::poll(fds.data(), fds.size(), timeoutMs) > 0)
        for (std::size_t i = 1; i < fds.size(); ++i)
            if (fds[i].revents & (POLLIN | POLLHUP | POLLERR))
                readFrom(*connections_[i - 1]);
    const auto now = std::chrono::steady_clock::now();
    if (fds[0].revents & POLLIN)
        if (auto s = acceptFrom(listener_)) {
            const std::size_t limit = config_.maxPeers ? config_.maxPeers : 2 * partition_.boards.size() + 4;
            std::size_t open = 0;
            for (const auto& c : connections_)
                open += c->socket.open() ? 1 : 0;
            if (open >= limit) {
                // Closed at once: neither an fd nor a buffer is held for it.
                ++refusedConnections_;
                if (!atLimit_)
                    events_.emplace_back("tile_link", "a peer refused: " + std::to_string(limit) +
                                                          " connections open (the limit; said once until fewer)");
                atLimit_ = true;
            } else {
                atLimit_ = false;
                auto c = std::make_unique<Connection>();
                c->socket = std::move(*s);
                c->opened = c->lastHeard = now;
                connections_.push_back(std::move(c));
            }
        }
    for (auto& c : connections_)
        if (c->socket.open() && c->board < 0 &&
            std::chrono::duration_cast<std::chrono::milliseconds>(now - c->opened).count() > config_.helloDeadlineMs) {
            ++silentDropped_;
            drop(*c, "no hello within " + std::to_string(config_.helloDeadlineMs) + " ms");
        }
    std::erase_if(connections_, [](const auto& c) { return !c->socket.open(); });
    decideExposures(now);
}

double Concentrator::lateness() const { return std::max(double(config_.lateFrames) * frameWallS_, config_.lateMinS); }

Status Concentrator::acceptStats(Connection& c, const Header& header, std::span<const std::uint8_t> payload)
{
    const std::size_t b = std::size_t(c.board);
    if (!decider_)
        return fail(Errc::invalid_argument, "stats of frame " + std::to_string(header.frame) +
                                                ": this concentrator runs no exposure control across boards");
    auto report = decodeStats(payload, partition_.boards[b].cameras);
    if (!report)
        return fail(Error(report.error()).context("frame " + std::to_string(header.frame) + ": "));
    if (header.frame == 0)
        return fail(Errc::invalid_argument, "stats of frame 0");
    if (!c.sendsStats)
        return fail(Errc::invalid_argument, "stats of frame " + std::to_string(header.frame) +
                                                " from a cluster whose hello did not announce them");
    // The window is the assembly's, not the decisions': a peer reporting frames ahead must not
    // move it (each decision it forced would push honest boards' statistics into "late").
    const std::uint64_t done = assembler_.doneThrough(), reach = 2 * config_.lateFrames + 2;
    if (header.frame <= lastDecided_ || header.frame + reach < done) { // late: the decision made
        if (decided_.empty())
            return fail(Errc::invalid_argument, "stats of frame " + std::to_string(header.frame) +
                                                    ": older than the assembly (done through frame " +
                                                    std::to_string(done) + ") and nothing decided yet");
        auto found = decided_.find(header.frame);
        if (found == decided_.end())
            found = std::prev(decided_.end());
        // Labelled as the answer to the statistics it sent (frame + 1) whichever decision it
        // carries: the cluster takes no answer for a frame it has not reported.
        sendExposure(c, header.frame + 1, found->second[b]);
        return ok();
    }
    if (header.frame > done + reach)
        return fail(Errc::invalid_argument, "stats of frame " + std::to_string(header.frame) +
                                                ": beyond the credit (exposure decided through frame " +
                                                std::to_string(lastDecided_) + ")");
    auto& pending = stats_[header.frame];
    if (pending.boards.empty()) {
        pending.boards.resize(partition_.boards.size());
        pending.first = std::chrono::steady_clock::now();
    }
    if (pending.boards[b])
        return fail(Errc::invalid_argument, "stats of frame " + std::to_string(header.frame) + " sent twice");
    pending.boards[b] = std::move(*report);
    if (statsMissingSaid_.size() > b && statsMissingSaid_[b]) {
        statsMissingSaid_[b] = false;
        events_.emplace_back("exposure", "cluster " + std::to_string(b) + ": statistics again from frame " +
                                             std::to_string(header.frame));
    }
    decideExposures(std::chrono::steady_clock::now());
    return ok();
}

// In frame order: a frame is decided when every board whose link sends statistics has
// reported it, or when it has waited lateness() since its first report (from who reported).
void Concentrator::decideExposures(std::chrono::steady_clock::time_point now)
{
    statsMissingSaid_.resize(partition_.boards.size(), false);
    while (!stats_.empty()) {
        auto it = stats_.begin();
        auto& pending = it->second;
        std::vector<std::size_t> missing;
        bool partial = false; // some board that sends statistics did not report this frame
        // Waited for: every board whose link is up and sends statistics, unless the assembly
        // counts it lost or it already missed a frame's decision (until it reports again): a
        // hung board costs the others one lateness, not one per frame.
        for (const auto& c : connections_)
            if (c->socket.open() && c->board >= 0 && c->sendsStats && !pending.boards[std::size_t(c->board)]) {
                partial = true;
                if (assembler_.up(std::size_t(c->board)) && !statsMissingSaid_[std::size_t(c->board)])
                    missing.push_back(std::size_t(c->board));
            }
        if (!missing.empty() && std::chrono::duration<double>(now - pending.first).count() < lateness())
            return;
        const std::uint64_t frame = it->first;
        if (partial)
            ++partialDecisions_;
        if (!missing.empty()) {
            for (const auto b : missing)
                if (!statsMissingSaid_[b]) {
                    statsMissingSaid_[b] = true;
                    events_.emplace_back("exposure", "cluster " + std::to_string(b) + ": no statistics for frame " +
                                                         std::to_string(frame) + " within " +
                                                         std::to_string(lateness()).substr(0, 5) +
                                                         " s: exposure decided from the boards that reported "
                                                         "(said once until it reports again)");
                }
        }
        auto commands = decider_(frame, pending.boards);
        bool fits = commands.size() == partition_.boards.size();
        for (std::size_t b = 0; fits && b < commands.size(); ++b)
            fits = commands[b].size() == partition_.boards[b].cameras;
        if (!fits) {
            events_.emplace_back("exposure", "frame " + std::to_string(frame) +
                                                 ": the exposure decision does not name every board's cameras: not sent");
            stats_.erase(it);
            continue;
        }
        ++decisions_;
        lastDecided_ = frame;
        for (auto& c : connections_)
            if (c->socket.open() && c->board >= 0 && pending.boards[std::size_t(c->board)])
                sendExposure(*c, frame + 1, commands[std::size_t(c->board)]);
        decided_[frame] = std::move(commands);
        while (decided_.size() > 64)
            decided_.erase(decided_.begin());
        stats_.erase(it);
    }
}

void Concentrator::sendExposure(Connection& c, std::uint64_t frame, const std::vector<ExposureCommand>& cameras)
{
    Header h;
    h.kind = Kind::exposure;
    h.board = kConcentratorId;
    h.boards = std::uint16_t(partition_.boards.size());
    h.frame = frame;
    h.version = c.version;
    if (auto s = c.socket.sendAll(encodeMessage(h, encodeExposure(cameras))); !s)
        drop(c, "exposure for frame " + std::to_string(frame) + ": " + s.error().message());
}

std::optional<Assembler::Frame> Concentrator::nextFrame()
{
    const auto now = std::chrono::steady_clock::now();
    auto frame = assembler_.next();
    if (!frame && out_ >= 2 && std::chrono::duration<double>(now - lastOut_).count() > lateness())
        frame = assembler_.expire();
    if (frame) {
        if (out_ >= 1) {
            const double dt = std::chrono::duration<double>(now - lastOut_).count();
            frameWallS_ = out_ == 1 ? dt : 0.8 * frameWallS_ + 0.2 * dt;
        }
        lastOut_ = now;
        ++out_;
    }
    return frame;
}

void Concentrator::sendAcks()
{
    const std::uint64_t done = assembler_.doneThrough();
    const auto now = std::chrono::steady_clock::now();
    for (auto& c : connections_) {
        if (!c->socket.open() || c->board < 0 || !c->synced || c->acked == ~std::uint64_t(0))
            continue;
        const bool heartbeat =
            std::chrono::duration_cast<std::chrono::milliseconds>(now - c->lastAck).count() >= config_.heartbeatMs;
        if (c->acked >= done && !heartbeat)
            continue;
        Header ack;
        ack.kind = Kind::ack;
        ack.board = kConcentratorId;
        ack.boards = std::uint16_t(partition_.boards.size());
        ack.frame = std::max(done, c->acked);
        ack.version = c->version;
        // A cluster that closed its end may have tiles and its bye still unread: a failed ack
        // stops the acks, the reads go on to the end of its stream.
        if (auto s = c->socket.sendAll(encodeMessage(ack, {})); !s)
            c->acked = ~std::uint64_t(0);
        else {
            c->acked = std::max(done, c->acked);
            c->lastAck = now;
        }
    }
}

ClusterLink::ClusterLink(Endpoint endpoint, std::uint16_t board, std::uint16_t boards, Hello hello)
    : endpoint_(std::move(endpoint)), board_(board), boards_(boards), hello_(hello)
{
}

Status ClusterLink::connect(std::uint64_t localFrame)
{
    auto s = connectTo(endpoint_);
    if (!s)
        return fail(s.error());
    socket_ = std::move(*s);
    Header hello;
    hello.kind = Kind::hello;
    hello.board = board_;
    hello.boards = boards_;
    if (auto sent = socket_.sendAll(encodeMessage(hello, encodeHello(hello_))); !sent) {
        socket_.close();
        return sent;
    }
    auto sync = socket_.receiveMessage(syncTimeoutMs, kSyncBytes);
    if (!sync || sync->first.kind != Kind::sync || sync->second.size() != kSyncBytes || sync->first.frame == 0) {
        socket_.close();
        return fail(Errc::io, "no sync from the concentrator: " +
                                  (sync ? std::string("got a ") + kindName(sync->first.kind) : sync.error().message()));
    }
    std::uint64_t window = 0;
    for (int i = 0; i < 4; ++i)
        window |= std::uint64_t(sync->second[std::size_t(i)]) << (8 * i);
    window_ = std::clamp<std::uint64_t>(window, 1, 64);
    offset_ = sync->first.frame - localFrame;
    acked_ = sync->first.frame - 1;
    // A new concentrator (restarted) numbers frames afresh: an answer of the old one must not
    // stand for, nor outrank, the new one's.
    exposure_.reset();
    statsSent_ = 0;
    return ok();
}

void ClusterLink::close()
{
    if (!socket_.open())
        return;
    Header bye;
    bye.kind = Kind::bye;
    bye.board = board_;
    bye.boards = boards_;
    bye.frame = lastFrame_;
    (void)socket_.sendAll(encodeMessage(bye, {}));
    socket_.close();
}

Status ClusterLink::readAcks(int timeoutMs)
{
    while (socket_.readable(timeoutMs)) {
        auto m = socket_.receiveMessage(1000, cameras_ ? std::uint32_t(kExposureHeadBytes + kExposureCameraBytes * cameras_) : 0);
        if (!m)
            return fail(Error(m.error()).context("from the concentrator"));
        if (m->first.kind == Kind::exposure && cameras_) {
            auto commands = decodeExposure(m->second, cameras_);
            if (!commands)
                return fail(Errc::invalid_argument, "protocol error: exposure of frame " +
                                                        std::to_string(m->first.frame) + " from the concentrator: " +
                                                        commands.error().message());
            // Only the answer to statistics sent (frame + 1 at most): one for a frame not yet
            // reported would outrank every later answer.
            if (m->first.frame > statsSent_ + 1)
                return fail(Errc::invalid_argument, "protocol error: exposure for frame " +
                                                        std::to_string(m->first.frame) + " from the concentrator, " +
                                                        "statistics were sent through frame " + std::to_string(statsSent_));
            if (!exposure_ || m->first.frame > exposure_->first)
                exposure_.emplace(m->first.frame, std::move(*commands));
        } else if (m->first.kind == Kind::ack)
            acked_ = std::max(acked_, m->first.frame);
        else
            return fail(Errc::invalid_argument, std::string("a ") + kindName(m->first.kind) + " from the concentrator");
        heard_ = std::chrono::steady_clock::now();
        timeoutMs = 0;
    }
    return ok();
}

Status ClusterLink::sendMessage(Kind kind, std::uint64_t frame, std::span<const std::uint8_t> payload)
{
    Header h;
    h.kind = kind;
    h.board = board_;
    h.boards = boards_;
    h.frame = frame;
    const auto bytes = encodeMessage(h, payload);
    auto s = socket_.sendAll(bytes);
    if (s)
        bytesSent_ += bytes.size();
    return s;
}

Result<std::vector<ExposureCommand>> ClusterLink::exchangeStats(std::uint64_t localFrame, const StatsReport& report,
                                                                int timeoutMs)
{
    cameras_ = report.cameras.size();
    if (!socket_.open())
        if (auto s = connect(localFrame); !s)
            return fail(s.error());
    const std::uint64_t frame = localFrame + offset_;
    Status s = sendMessage(Kind::stats, frame, encodeStats(report));
    if (s)
        statsSent_ = std::max(statsSent_, frame);
    const auto start = std::chrono::steady_clock::now();
    while (s) {
        if (exposure_ && exposure_->first > frame)
            return exposure_->second;
        const auto now = std::chrono::steady_clock::now();
        if (now - std::max(heard_, start) > std::chrono::milliseconds(creditTimeoutMs)) {
            s = fail(Errc::timeout, "no exposure for frame " + std::to_string(frame + 1) + ": no word from the "
                                    "concentrator in " + std::to_string(creditTimeoutMs) + " ms");
            break;
        }
        if (now - start > std::chrono::milliseconds(timeoutMs))
            return fail(Errc::timeout, "no exposure for frame " + std::to_string(frame + 1) +
                                           " from the concentrator within " + std::to_string(timeoutMs) + " ms");
        s = readAcks(50);
    }
    socket_.close();
    return fail(s.error());
}

Status ClusterLink::sendTile(std::uint64_t localFrame, std::uint64_t timestampNs, const lut::BoardTile& tile)
{
    if (!socket_.open())
        if (auto s = connect(localFrame); !s)
            return s;
    const std::uint64_t frame = localFrame + offset_;
    Status s = readAcks(0);
    // The wait ends when the concentrator says nothing for creditTimeoutMs (it sends an ack
    // every heartbeat while alive), however long the assembly takes.
    const auto waitStart = std::chrono::steady_clock::now();
    while (s && frame > acked_ + window_) {
        const auto now = std::chrono::steady_clock::now();
        if (now - std::max(heard_, waitStart) > std::chrono::milliseconds(creditTimeoutMs)) {
            s = fail(Errc::timeout, "no credit from the concentrator for frame " + std::to_string(frame) +
                                        ": no word from it in " + std::to_string(creditTimeoutMs) + " ms");
            break;
        }
        s = readAcks(100);
    }
    Header h;
    h.board = board_;
    h.boards = boards_;
    h.frame = frame;
    h.timestampNs = timestampNs;
    if (s) {
        h.kind = Kind::owned;
        const auto owned = encodeMessage(h, tile.owned);
        h.kind = Kind::partials;
        const auto partials = encodeMessage(h, tile.partials);
        s = socket_.sendAll(owned);
        if (s)
            s = socket_.sendAll(partials);
        if (s) {
            bytesSent_ += owned.size() + partials.size();
            lastFrame_ = frame;
        }
    }
    if (!s)
        socket_.close();
    return s;
}

} // namespace camhead::cluster
