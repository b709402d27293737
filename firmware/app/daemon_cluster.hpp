// camheadd on a board of a multi-board head (issue #22, docs/tile-link.md): a cluster's tile
// sink (its share of every frame, from its cameras' frames and its board LUT, over the tile
// link) and the concentrator's state. The Daemon runs them (daemon_cluster.cpp).
#pragma once

#include "camhead/cluster/assembly.hpp"
#include "camhead/cluster/link.hpp"
#include "camhead/cluster/ptp.hpp"
#include "camhead/pipeline/exposure.hpp"
#include "log.hpp"

#include <memory>
#include <string>
#include <vector>

namespace camhead::app {

// --ae cluster (a cluster board): exposure control across boards. After each frame its
// cameras' statistics go to the concentrator, whose controller (its own --ae, e.g. global)
// decides over every board's cameras; the answer is this board's cameras' exposure for the
// next frame, as a single board's controller answers for all of them. Before the link is up
// (frame 0) the first exposure is --ae global's; without an answer (the link down, none in
// kAnswerTimeoutMs) the last exposure is kept (said once until answers come again).
class RemoteExposure final : public pipeline::ExposureController {
public:
    explicit RemoteExposure(Log& log);
    // `cameras`: the board's in the partition (its rig's slots 0..cameras-1); a camera the
    // streamer lacks (absent at bring-up) is reported down.
    void attach(cluster::ClusterLink* link, std::size_t cameras)
    {
        link_ = link;
        cameras_ = cameras;
    }
    std::vector<pipeline::ExposureRequest> update(std::uint64_t frame,
                                                  std::span<const pipeline::CameraFrameStats> cameras) override;
    std::string spec() const override { return "cluster"; }
    void setControlDelay(int frames) override { delay_ = frames; }
    std::uint64_t answers() const { return answers_; }
    std::uint64_t kept() const { return kept_; }
    static constexpr int kAnswerTimeoutMs = 30000;

private:
    Log& log_;
    cluster::ClusterLink* link_ = nullptr;
    std::size_t cameras_ = 0;
    std::unique_ptr<pipeline::ExposureController> initial_; // --ae global's first exposure
    std::vector<pipeline::ExposureRequest> last_;
    int delay_ = 2;
    std::uint64_t answers_ = 0, kept_ = 0;
    bool keepingSaid_ = false;
};

struct ClusterRun {
    cluster::PartitionInfo partition;
    int board = -1; // a cluster's board index
    double bandwidth = 0;
    double need = 0; // bytes/s this cluster's link needs at its frame rate
    std::string endpoint;
    // frame_sync "ptp" (real boards): the offset read through pmc at the start and every
    // kPtpCheckFrames frames; beyond the bound or unreadable is logged (once per state change)
    // and counted, and tiles then carry the board's own clock instead of PTP time.
    std::optional<board::PtpDesc> ptp;
    bool ptpGood = false;
    std::int64_t ptpOffsetNs = 0;
    std::uint64_t ptpChecks = 0, ptpBeyond = 0, ptpUnread = 0;
    std::string ptpState; // the last check's verdict ("ok" or the error)
    // A cluster:
    std::unique_ptr<cluster::ClusterLink> link;
    std::uint64_t tilesSent = 0, tilesUnsent = 0, linkDowns = 0;
    bool linkWasUp = false;
    // A concentrator:
    std::unique_ptr<cluster::Concentrator> concentrator;
    std::uint64_t joinWaitMs = 0;
    // Exposure control across boards (its --ae over every board's cameras): the last decision.
    std::unique_ptr<pipeline::ExposureController> exposure;
    int exposureDelay = -1;
    std::uint64_t exposureFrame = 0; // the frame the last decision applies from
    std::vector<std::vector<cluster::ExposureCommand>> exposureLast;
};

} // namespace camhead::app
