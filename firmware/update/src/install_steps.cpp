// Durable, numbered install steps with a power-loss hook for tests (CAMHEAD_FLASH_CRASH_AT=k).
#include "camhead/update/install_steps.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace camhead::update {

namespace fs = std::filesystem;

namespace {

Status osError(const std::string& what)
{
    return fail(Errc::io, what + ": " + std::strerror(errno));
}

Status writeAll(int fd, std::string_view data, const std::string& what)
{
    while (!data.empty()) {
        const ssize_t n = ::write(fd, data.data(), data.size());
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return osError("write " + what);
        }
        data.remove_prefix(static_cast<std::size_t>(n));
    }
    return ok();
}

Status syncDir(const fs::path& dir)
{
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return osError("open " + dir.string());
    const int rc = ::fsync(fd);
    ::close(fd);
    return rc == 0 ? ok() : osError("fsync " + dir.string());
}

// Power is gone: no cleanup, no flush of anything not yet written.
[[noreturn]] void powerLoss() { ::_exit(InstallSteps::crashExitStatus); }

// Writes data to an open fd (torn: half of it, then the power is gone), fsyncs and closes it.
Status writeToFd(int fd, const fs::path& file, std::string_view data, bool torn)
{
    if (torn) {
        (void)writeAll(fd, data.substr(0, data.size() / 2), file.string());
        powerLoss();
    }
    auto status = writeAll(fd, data, file.string());
    if (status && ::fsync(fd) != 0)
        status = osError("fsync " + file.string());
    ::close(fd);
    return status;
}

Status writeFd(const fs::path& file, int flags, unsigned mode, std::string_view data, bool torn)
{
    const int fd = ::open(file.c_str(), flags | O_WRONLY | O_CLOEXEC, mode);
    if (fd < 0)
        return osError("open " + file.string());
    return writeToFd(fd, file, data, torn);
}

} // namespace

InstallSteps::InstallSteps()
{
    if (const char* at = std::getenv("CAMHEAD_FLASH_CRASH_AT"))
        crashAt_ = std::atoi(at);
}

bool InstallSteps::tearThisStep() { return ++done_ == crashAt_; }

Status InstallSteps::writeFile(const fs::path& file, std::string_view data, unsigned mode)
{
    const bool torn = tearThisStep();
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec)
        return fail(Errc::io, "create " + file.parent_path().string() + ": " + ec.message());
    // A unique temporary (a fixed "<file>.tmp" would replace a payload of that name).
    std::string tmp = file.string() + ".XXXXXX";
    const int fd = ::mkostemp(tmp.data(), O_CLOEXEC);
    if (fd < 0)
        return osError("create a temporary next to " + file.string());
    if (::fchmod(fd, static_cast<mode_t>(mode)) != 0) {
        auto status = osError("chmod " + tmp);
        ::close(fd);
        ::unlink(tmp.c_str());
        return status;
    }
    if (auto s = writeToFd(fd, file, data, torn); !s) {
        ::unlink(tmp.c_str());
        return s;
    }
    if (::rename(tmp.c_str(), file.c_str()) != 0) {
        auto status = osError("rename " + tmp);
        ::unlink(tmp.c_str());
        return status;
    }
    return syncDir(file.parent_path());
}

Status InstallSteps::overwriteFile(const fs::path& file, std::string_view data)
{
    const bool torn = tearThisStep();
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (auto s = writeFd(file, O_CREAT, 0644, data, torn); !s)
        return s;
    return syncDir(file.parent_path());
}

Status InstallSteps::removeFile(const fs::path& file)
{
    if (tearThisStep())
        powerLoss();
    std::error_code ec;
    fs::remove(file, ec);
    if (ec)
        return fail(Errc::io, "remove " + file.string() + ": " + ec.message());
    return syncDir(file.parent_path());
}

Status InstallSteps::removeTree(const fs::path& dir)
{
    const bool torn = tearThisStep();
    std::error_code ec;
    if (!fs::exists(dir, ec))
        return ok();
    if (torn) {
        // Half the files gone.
        bool odd = false;
        for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it); ++it)
            if (it->is_regular_file() && (odd = !odd))
                fs::remove(it->path(), ec);
        powerLoss();
    }
    fs::remove_all(dir, ec);
    if (ec)
        return fail(Errc::io, "remove " + dir.string() + ": " + ec.message());
    return syncDir(dir.parent_path());
}

Status InstallSteps::pointLink(const fs::path& link, const std::string& target)
{
    if (tearThisStep())
        powerLoss();
    const fs::path tmp = link.string() + ".tmp";
    std::error_code ec;
    fs::remove(tmp, ec);
    if (::symlink(target.c_str(), tmp.c_str()) != 0)
        return osError("symlink " + tmp.string());
    if (::rename(tmp.c_str(), link.c_str()) != 0)
        return osError("rename " + tmp.string());
    return syncDir(link.parent_path());
}

} // namespace camhead::update
