// linuxptp's config files, command lines and pmc's TIME_STATUS_NP (docs/tile-link.md). The
// option names are those of ptp4l(8), phc2sys(8) and pmc(8) (linuxptp 3.1).
#include "camhead/cluster/ptp.hpp"

#include "camhead/base/file_io.hpp"

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
#include <map>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace camhead::cluster {

namespace {

const char* transportName(board::PtpDesc::Transport t)
{
    return t == board::PtpDesc::Transport::udpv6 ? "UDPv6" : t == board::PtpDesc::Transport::l2 ? "L2" : "UDPv4";
}

std::string header(const std::string& boardName, const char* program)
{
    // The board's name is not checked by the board file's reader: a newline in it would end
    // this comment and let the rest be read as options. Only printable ASCII goes in.
    std::string name;
    for (char c : boardName)
        name += static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f ? c : '?';
    return "# " + std::string(program) + " for camhead board " + name +
           " (frame_sync \"ptp\"): written by camheadd from the board file's \"ptp\"; edits are overwritten\n";
}

std::string fileText(const std::vector<std::string>& argv)
{
    std::string line;
    for (const auto& a : argv)
        line += (line.empty() ? "" : " ") + a;
    return line + "\n";
}

constexpr std::size_t kMaxPmcOutput = 64 * 1024;

} // namespace

std::string ptp4lConfig(const board::PtpDesc& ptp, const std::string& boardName)
{
    using Clock = board::PtpDesc::Clock;
    std::string text = header(boardName, "ptp4l");
    text += "[global]\n";
    text += "domainNumber " + std::to_string(ptp.domain) + "\n";
    text += "priority1 " + std::to_string(ptp.priority1) + "\n";
    // A slave never becomes a master (slaveOnly); a master never takes another's time (its
    // port masterOnly, below).
    text += "slaveOnly " + std::string(ptp.clock == Clock::slave ? "1" : "0") + "\n";
    text += "time_stamping " + std::string(ptp.hardwareTimestamps ? "hardware" : "software") + "\n";
    text += "network_transport " + std::string(transportName(ptp.transport)) + "\n";
    text += "delay_mechanism " + std::string(ptp.delay == board::PtpDesc::Delay::p2p ? "P2P" : "E2E") + "\n";
    text += "logSyncInterval " + std::to_string(ptp.logSyncInterval) + "\n";
    text += "[" + ptp.interface + "]\n";
    text += "masterOnly " + std::string(ptp.clock == Clock::master ? "1" : "0") + "\n";
    return text;
}

std::string phc2sysConfig(const board::PtpDesc& ptp, const std::string& boardName)
{
    std::string text = header(boardName, "phc2sys");
    text += "[global]\n";
    text += "domainNumber " + std::to_string(ptp.domain) + "\n";
    return text;
}

std::vector<std::string> ptp4lCommand(const board::PtpDesc& ptp)
{
    return {"ptp4l", "-f", (ptp.configDir / "ptp4l.conf").string()};
}

// Automatic (-a): phc2sys follows ptp4l's port state; -r steers the system clock from the PHC,
// -rr (a master) also lets the system clock be the time source the PHC follows.
std::vector<std::string> phc2sysCommand(const board::PtpDesc& ptp)
{
    return {"phc2sys", "-f", (ptp.configDir / "phc2sys.conf").string(), "-a",
            ptp.clock == board::PtpDesc::Clock::master ? "-rr" : "-r"};
}

std::vector<std::string> pmcTimeStatusCommand(const board::PtpDesc& ptp)
{
    return {"pmc", "-u", "-b", "0", "-d", std::to_string(ptp.domain), "GET TIME_STATUS_NP"};
}

Result<PtpFiles> writePtpConfig(const board::PtpDesc& ptp, const std::string& boardName)
{
    std::error_code ec;
    std::filesystem::create_directories(ptp.configDir, ec);
    if (ec)
        return fail(Errc::io, "ptp: cannot make " + ptp.configDir.string() + ": " + ec.message());
    PtpFiles files{ptp.configDir / "ptp4l.conf", ptp.configDir / "phc2sys.conf", ptp.configDir / "commands"};
    if (auto s = writeFileAtomic(files.ptp4l.string(), ptp4lConfig(ptp, boardName)); !s)
        return fail(Error(s.error()).context("ptp: "));
    if (auto s = writeFileAtomic(files.phc2sys.string(), phc2sysConfig(ptp, boardName)); !s)
        return fail(Error(s.error()).context("ptp: "));
    if (auto s = writeFileAtomic(files.commands.string(), fileText(ptp4lCommand(ptp)) + fileText(phc2sysCommand(ptp)));
        !s)
        return fail(Error(s.error()).context("ptp: "));
    return files;
}

Result<PtpTimeStatus> parseTimeStatus(std::string_view text)
{
    if (text.size() > kMaxPmcOutput)
        return fail(Errc::parse, "pmc: " + std::to_string(text.size()) + " bytes of output (at most 64 KiB)");
    // pmc spells it MANAGMENT in older versions, MANAGEMENT in newer ones.
    std::size_t at = text.find("RESPONSE MANAGEMENT TIME_STATUS_NP");
    if (at == std::string_view::npos)
        at = text.find("RESPONSE MANAGMENT TIME_STATUS_NP");
    if (at == std::string_view::npos)
        return fail(Errc::parse, "pmc: no TIME_STATUS_NP response (is ptp4l running, in this domain?)");
    if (text.find("TIME_STATUS_NP", text.find('\n', at) == std::string_view::npos ? text.size() : text.find('\n', at)) !=
        std::string_view::npos)
        return fail(Errc::parse, "pmc: more than one TIME_STATUS_NP response (-b 0 asks the local ptp4l only)");
    std::map<std::string, std::string> fields;
    std::size_t pos = text.find('\n', at);
    while (pos != std::string_view::npos && pos < text.size()) {
        const std::size_t end = std::min(text.find('\n', pos + 1), text.size());
        std::string_view line = text.substr(pos + 1, end - pos - 1);
        pos = end < text.size() ? end : std::string_view::npos;
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string_view::npos)
            continue;
        line.remove_prefix(first);
        while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r'))
            line.remove_suffix(1);
        const auto gap = line.find_first_of(" \t");
        if (gap == std::string_view::npos)
            return fail(Errc::parse, "pmc: \"" + std::string(line.substr(0, 40)) + "\" is not a field and its value");
        const std::string key(line.substr(0, gap));
        std::string_view value = line.substr(gap);
        value.remove_prefix(value.find_first_not_of(" \t"));
        if (!fields.emplace(key, std::string(value)).second)
            return fail(Errc::parse, "pmc: " + key + " twice");
    }
    const auto need = [&](const char* key) -> Result<std::string> {
        const auto it = fields.find(key);
        if (it == fields.end())
            return fail(Errc::parse, std::string("pmc: TIME_STATUS_NP without ") + key);
        return it->second;
    };
    // A field of decimal digits, optionally signed; what does not fit 64 bits is not pmc's.
    const auto integer = [&](const char* key, bool sign) -> Result<std::uint64_t> {
        auto field = need(key);
        if (!field)
            return fail(field.error());
        const std::string& v = *field;
        const auto bad = [&] {
            return fail(Errc::parse, std::string("pmc: ") + key + " \"" + v.substr(0, 40) + "\" is not an integer");
        };
        std::size_t i = 0;
        bool negative = false;
        if (sign && i < v.size() && (v[i] == '-' || v[i] == '+'))
            negative = v[i++] == '-';
        if (i == v.size())
            return bad();
        std::uint64_t n = 0;
        for (; i < v.size(); ++i) {
            if (v[i] < '0' || v[i] > '9' || __builtin_mul_overflow(n, 10u, &n) ||
                __builtin_add_overflow(n, std::uint64_t(v[i] - '0'), &n))
                return bad();
        }
        if (sign && n > std::uint64_t(INT64_MAX))
            return bad();
        return negative ? std::uint64_t(-std::int64_t(n)) : n;
    };
    PtpTimeStatus status;
    auto offset = integer("master_offset", true);
    if (!offset)
        return fail(offset.error());
    status.masterOffsetNs = std::int64_t(*offset);
    auto ingress = integer("ingress_time", false);
    if (!ingress)
        return fail(ingress.error());
    status.ingressTimeNs = *ingress;
    auto present = need("gmPresent");
    if (!present)
        return fail(present.error());
    if (*present != "true" && *present != "false")
        return fail(Errc::parse, "pmc: gmPresent \"" + present->substr(0, 40) + "\" is neither true nor false");
    status.gmPresent = *present == "true";
    auto gm = need("gmIdentity");
    if (!gm)
        return fail(gm.error());
    // xxxxxx.xxxx.xxxxxx: 8 bytes as hex, dots after the 3rd and 5th.
    bool idOk = gm->size() == 18 && (*gm)[6] == '.' && (*gm)[11] == '.';
    for (std::size_t i = 0; idOk && i < gm->size(); ++i)
        idOk = i == 6 || i == 11 || std::isxdigit(static_cast<unsigned char>((*gm)[i]));
    if (!idOk)
        return fail(Errc::parse, "pmc: gmIdentity \"" + gm->substr(0, 40) + "\" is not a clock identity");
    status.gmIdentity = *gm;
    return status;
}

Status checkOffset(const PtpTimeStatus& status, const board::PtpDesc& ptp)
{
    // Only a clock told to be the master may be its own: an "auto" clock that lost its
    // grandmaster and took the role runs free, and its offset 0 says nothing.
    if (!status.gmPresent && ptp.clock != board::PtpDesc::Clock::master)
        return fail(Errc::not_found, std::string("PTP: no grandmaster present (a") +
                                         (ptp.clock == board::PtpDesc::Clock::slave ? " slave" : "n auto") +
                                         " clock follows none)");
    const double offset = std::fabs(double(status.masterOffsetNs));
    if (offset > ptp.maxOffsetNs)
        return fail(Errc::mismatch, "PTP offset " + std::to_string(status.masterOffsetNs) + " ns beyond the bound of " +
                                        std::to_string(std::llround(ptp.maxOffsetNs)) + " ns");
    return ok();
}

Result<PtpTimeStatus> readTimeStatus(const board::PtpDesc& ptp, int timeoutMs)
{
    const auto argv = pmcTimeStatusCommand(ptp);
    std::vector<char*> args;
    for (const auto& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    int fds[2];
    if (pipe(fds) != 0)
        return fail(Errc::io, std::string("pmc: pipe: ") + std::strerror(errno));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    pid_t pid = -1;
    const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    if (spawned != 0) {
        ::close(fds[0]);
        return fail(Errc::not_found, std::string("pmc: cannot run it: ") + std::strerror(spawned));
    }
    std::string out;
    bool timedOut = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    while (out.size() <= kMaxPmcOutput) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            timedOut = true;
            break;
        }
        pollfd p{fds[0], POLLIN, 0};
        if (::poll(&p, 1, int(left.count())) <= 0)
            continue;
        char buf[4096];
        const ssize_t n = ::read(fds[0], buf, sizeof buf);
        if (n <= 0)
            break;
        out.append(buf, std::size_t(n));
    }
    ::close(fds[0]);
    if (timedOut || out.size() > kMaxPmcOutput)
        ::kill(pid, SIGKILL);
    int wstatus = 0;
    ::waitpid(pid, &wstatus, 0);
    if (timedOut)
        return fail(Errc::timeout, "pmc: no answer within " + std::to_string(timeoutMs) + " ms");
    // Where the spawn cannot report a failed exec (posix_spawnp under qemu-user, some libcs),
    // the child exits 127, the shell's "command not found".
    if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 127 && out.empty())
        return fail(Errc::not_found, "pmc: cannot run it (exit status 127: not found)");
    return parseTimeStatus(out);
}

std::uint64_t ptpTimeNs()
{
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return std::uint64_t(ts.tv_sec) * 1'000'000'000ull + std::uint64_t(ts.tv_nsec);
}

} // namespace camhead::cluster
