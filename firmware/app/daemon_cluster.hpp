// camheadd on a board of a multi-board head (issue #22, docs/tile-link.md): a cluster's tile
// sink (its share of every frame, from its cameras' frames and its board LUT, over the tile
// link) and the concentrator's state. The Daemon runs them (daemon_cluster.cpp).
#pragma once

#include "camhead/cluster/assembly.hpp"
#include "camhead/cluster/link.hpp"
#include "camhead/cluster/ptp.hpp"

#include <memory>
#include <string>
#include <vector>

namespace camhead::app {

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
};

} // namespace camhead::app
