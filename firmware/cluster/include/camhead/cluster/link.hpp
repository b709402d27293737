// The two ends of the tile link: the concentrator's listener (every cluster's connection read
// without blocking, each message checked, a bad one dropping its connection), and a cluster's
// sender (hello, the sync that gives its frame numbers, the credit window of acks).
#pragma once

#include "camhead/cluster/assembly.hpp"
#include "camhead/cluster/tile_link.hpp"

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace camhead::cluster {

struct ConcentratorConfig {
    Endpoint listen;
    double bandwidthBytesPerS = 0; // each link's modelled bandwidth
    std::uint64_t lateFrames = 2;  // the credit window; frames a cluster may be late
    double lateMinS = 0.5;         // the wall-time lateness is never judged shorter than this
    // Peers: a connection that has not said hello within helloDeadlineMs is dropped; at most
    // maxPeers connections at once (0: 2 x boards + 4), a new one beyond it is closed at once;
    // a board's slot held by a connection silent for takeoverSilentMs goes to a new hello.
    int helloDeadlineMs = 2000;
    std::size_t maxPeers = 0;
    int takeoverSilentMs = 2000;
    // Every synced cluster hears an ack at least this often (the same frame again when nothing
    // was assembled): its credit timeout measures the concentrator's silence, not the
    // assembly's pace, so any late_min_s (a slow or hung cluster judged late after minutes) keeps
    // the healthy clusters' links.
    int heartbeatMs = 1000;
    // A hello whose PTP offset is beyond this (ns) is reported (an event, ptpBeyond()), not
    // refused; 0: not judged (a concentrator without PTP).
    double ptpMaxOffsetNs = 0;
};

// Exposure control across boards (docs/tile-link.md): the statistics of one frame from every
// board that reported (empty: it did not, or its cameras are down) in, each board's cameras'
// commands out (one vector per board of the partition, its cameras in its order).
using ExposureDecider = std::function<std::vector<std::vector<ExposureCommand>>(
    std::uint64_t frame, const std::vector<std::optional<StatsReport>>& boards)>;

class Concentrator {
public:
    static Result<std::unique_ptr<Concentrator>> start(const PartitionInfo& partition, lut::StitchParams params,
                                                       ConcentratorConfig config);
    // Waits up to timeoutMs for connections and messages and handles what came in; sends the
    // acks when frames were assembled (call after taking frames out of assembler()).
    void poll(int timeoutMs);
    void sendAcks();
    // The next assembled frame: the assembler's, or, when the next frame has waited more than
    // lateFrames times the wall time a frame has taken so far (two frame periods of the rate
    // the head actually runs at; at least lateMinS), that frame without the clusters it waits for.
    std::optional<Assembler::Frame> nextFrame();
    Assembler& assembler() { return assembler_; }
    const Assembler& assembler() const { return assembler_; }
    // Log lines (name, text): refusals, joins, the per-link bandwidth; each once.
    std::vector<std::pair<std::string, std::string>> takeEvents();
    std::size_t connections() const; // of clusters that said hello
    std::size_t peers() const;       // every open connection
    std::uint64_t rejected() const { return rejected_; }
    std::uint64_t refusedConnections() const { return refusedConnections_; } // beyond maxPeers
    std::uint64_t silentDropped() const { return silentDropped_; }
    std::uint64_t ptpBeyond() const { return ptpBeyond_; } // hellos with a PTP offset beyond the bound // no hello in time, or a silent slot taken over
    // Per board: the bandwidth its link needs at its frame rate (0 before its hello).
    const std::vector<double>& linkNeed() const { return need_; }
    std::vector<std::uint64_t> framesReceived() const { return received_; }

    // Exposure control across boards: stats messages are pooled per frame; once every board
    // whose link sends them has reported frame N (or the lateness of nextFrame() has passed
    // since the first report: decided from who reported, the others said once), `decider` is
    // called for N and every such board is sent its exposure for frame N + 1. Without a
    // decider a stats message is refused.
    void setExposureDecider(ExposureDecider decider) { decider_ = std::move(decider); }
    std::uint64_t exposureDecisions() const { return decisions_; }
    std::uint64_t exposureDecisionsPartial() const { return partialDecisions_; } // without some board
    std::uint64_t lastExposureFrame() const { return lastDecided_; }

private:
    Concentrator(const PartitionInfo& partition, lut::StitchParams params, ConcentratorConfig config, Socket listener);
    struct Connection {
        Socket socket;
        int board = -1;
        std::vector<std::uint8_t> buffer;
        std::uint64_t acked = 0;
        std::uint64_t syncFrame = 0; // its sync, held until every cluster has said hello
        bool synced = false;         // its sync was sent (acks may follow)
        std::uint16_t version = kVersion; // the hello's: every message to it carries it
        bool sendsStats = false;          // its hello said kHelloSendsStats (exposure control across boards)
        std::chrono::steady_clock::time_point opened, lastHeard, lastAck;
    };
    Status sendSync(Connection& c);
    void drop(Connection& c, const std::string& why);
    void readFrom(Connection& c);
    Status handle(Connection& c, const Header& header, std::span<const std::uint8_t> payload);
    std::size_t expectedPayload(const Connection& c, const Header& header) const;
    Status acceptStats(Connection& c, const Header& header, std::span<const std::uint8_t> payload);
    void decideExposures(std::chrono::steady_clock::time_point now);
    void sendExposure(Connection& c, std::uint64_t frame, const std::vector<ExposureCommand>& cameras);
    double lateness() const; // seconds a frame may wait: max(lateFrames x the mean frame wall time, lateMinS)

    const PartitionInfo& partition_;
    ConcentratorConfig config_;
    Socket listener_;
    Assembler assembler_;
    std::vector<std::unique_ptr<Connection>> connections_;
    std::vector<std::pair<std::string, std::string>> events_;
    std::uint64_t rejected_ = 0, refusedConnections_ = 0, silentDropped_ = 0, ptpBeyond_ = 0;
    bool atLimit_ = false; // the peer limit was said (once until it is below again)
    std::vector<double> need_;
    std::vector<std::uint64_t> received_;
    std::chrono::steady_clock::time_point lastOut_{};
    double frameWallS_ = 0; // mean wall time between frames out (after the first)
    std::uint64_t out_ = 0;
    // Exposure control across boards.
    struct PendingStats {
        std::vector<std::optional<StatsReport>> boards;
        std::chrono::steady_clock::time_point first;
    };
    ExposureDecider decider_;
    std::map<std::uint64_t, PendingStats> stats_;                                // by frame, undecided
    std::map<std::uint64_t, std::vector<std::vector<ExposureCommand>>> decided_; // the last 64 decisions
    std::uint64_t lastDecided_ = 0, decisions_ = 0, partialDecisions_ = 0;
    std::vector<bool> statsMissingSaid_;
};

// A cluster's end. connect() says hello and waits for the sync (at the start, the concentrator
// answers when every cluster has said hello: all start at frame 1 together); sendTile
// numbers the frame from the sync, waits for credit, and sends both messages. Errors mean the
// link is down: the caller logs it and the next sendTile tries to connect again.
class ClusterLink {
public:
    ClusterLink(Endpoint endpoint, std::uint16_t board, std::uint16_t boards, Hello hello);
    Status sendTile(std::uint64_t localFrame, std::uint64_t timestampNs, const lut::BoardTile& tile);
    // Connects now (sendTile connects when it is not): localFrame is the next frame it sends.
    Status open(std::uint64_t localFrame) { return connect(localFrame); }
    bool connected() const { return socket_.open(); }
    // Exposure control across boards: the statistics of local frame `localFrame` (connecting
    // first when the link is down) to the concentrator, then its answer for the next frame
    // waited for (acks handled meanwhile) while it talks, at most timeoutMs. An error means the
    // link is down (closed; a malformed answer is a protocol error) or no answer came in time
    // (the link is kept): the caller keeps its last exposure.
    Result<std::vector<ExposureCommand>> exchangeStats(std::uint64_t localFrame, const StatsReport& report,
                                                       int timeoutMs);
    // The end of the stream: a bye after the last frame sent, then the link closed.
    void close();
    std::uint64_t lastFrame() const { return lastFrame_; } // the link's number of the last frame sent
    std::uint64_t bytesSent() const { return bytesSent_; }
    int syncTimeoutMs = 60000; // the start waits for every cluster's hello
    int creditTimeoutMs = 10000; // without a word (an ack) from the concentrator while waiting for credit

private:
    Status connect(std::uint64_t localFrame);
    Status readAcks(int timeoutMs);
    Status sendMessage(Kind kind, std::uint64_t frame, std::span<const std::uint8_t> payload);

    Endpoint endpoint_;
    std::uint16_t board_, boards_;
    Hello hello_;
    Socket socket_;
    std::uint64_t offset_ = 0; // link frame = local frame + offset
    std::uint64_t window_ = 3;
    std::uint64_t acked_ = 0;
    std::chrono::steady_clock::time_point heard_{}; // the last ack
    std::uint64_t lastFrame_ = 0;
    std::uint64_t bytesSent_ = 0;
    std::size_t cameras_ = 0; // set by exchangeStats: exposure messages of this size are read
    std::optional<std::pair<std::uint64_t, std::vector<ExposureCommand>>> exposure_; // the newest
    std::uint64_t statsSent_ = 0; // the newest frame whose statistics went to this concentrator
};

} // namespace camhead::cluster
