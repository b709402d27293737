// PTP for the boards of a head (issue #22 item 4, docs/tile-link.md): the firmware writes the
// config files of linuxptp's ptp4l (the PTP port on the board's Ethernet, its PHC disciplined to
// the grandmaster) and phc2sys (the system clock from the PHC, automatic mode following ptp4l's
// port state), and reads the clock's offset from the master through pmc's
// 'GET TIME_STATUS_NP'. A board whose offset is beyond its bound is reported, not accepted.
// Emulated boards have no PTP hardware clock (their board files cannot ask for it); the
// generation and the parser are tested on their own (test_tile_link [ptp]).
#pragma once

#include "camhead/base/result.hpp"
#include "camhead/board/board.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace camhead::cluster {

// ptp4l's config file ([global] and the interface's section), phc2sys's ([global]).
std::string ptp4lConfig(const board::PtpDesc& ptp, const std::string& boardName);
std::string phc2sysConfig(const board::PtpDesc& ptp, const std::string& boardName);
// The command lines that run them on those files (argv), and pmc's query of the offset.
std::vector<std::string> ptp4lCommand(const board::PtpDesc& ptp);
std::vector<std::string> phc2sysCommand(const board::PtpDesc& ptp);
std::vector<std::string> pmcTimeStatusCommand(const board::PtpDesc& ptp);

struct PtpFiles {
    std::filesystem::path ptp4l, phc2sys, commands; // commands: both command lines, one a line
};
// Writes ptp.configDir/{ptp4l.conf, phc2sys.conf, commands} (each atomically).
Result<PtpFiles> writePtpConfig(const board::PtpDesc& ptp, const std::string& boardName);

// What 'pmc -u -b 0 GET TIME_STATUS_NP' says of the local ptp4l.
struct PtpTimeStatus {
    std::int64_t masterOffsetNs = 0; // this clock minus the master's
    std::uint64_t ingressTimeNs = 0; // when the last Sync came in (PTP time)
    bool gmPresent = false;          // false: no master seen (this clock is its own grandmaster)
    std::string gmIdentity;          // xxxxxx.xxxx.xxxxxx
};
// The response's fields, or Errc::parse naming what is wrong: no response (ptp4l not running),
// a field missing, twice, or not of its form, text that is not pmc's, more than 64 KiB.
Result<PtpTimeStatus> parseTimeStatus(std::string_view pmcOutput);
// ok, or Errc::mismatch ("PTP offset 2400 ns beyond the bound of 1000 ns"), or (a clock that
// must follow a master) Errc::not_found when no grandmaster is present.
Status checkOffset(const PtpTimeStatus& status, const board::PtpDesc& ptp);
// Runs pmcTimeStatusCommand (its output read for timeoutMs at most, the process then killed)
// and parses it; a program that cannot be started is Errc::not_found.
Result<PtpTimeStatus> readTimeStatus(const board::PtpDesc& ptp, int timeoutMs = 2000);
// The board's PTP-disciplined time (CLOCK_REALTIME, which phc2sys steers) in ns.
std::uint64_t ptpTimeNs();

} // namespace camhead::cluster
