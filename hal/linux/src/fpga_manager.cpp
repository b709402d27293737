// Bitstream loading through /sys/class/fpga_manager.
#include "camhead/hal/linux/fpga_manager.hpp"

#include "sysfs.hpp"

#include <cstdio>

namespace camhead::hal::linux {

namespace {

std::string lastComponent(const std::string& path)
{
    std::string trimmed = path;
    while (trimmed.size() > 1 && trimmed.back() == '/')
        trimmed.pop_back();
    const auto slash = trimmed.find_last_of('/');
    return slash == std::string::npos ? trimmed : trimmed.substr(slash + 1);
}

} // namespace

FpgaManager::FpgaManager(std::string sysfsDir)
    : sysfsDir_(std::move(sysfsDir)), name_(lastComponent(sysfsDir_))
{
}

Result<std::string> FpgaManager::state() const
{
    auto text = sysfs::readTrimmed(sysfsDir_ + "/state");
    if (!text)
        return fail(text.error().context(name_));
    return text;
}

Status FpgaManager::load(std::string_view firmwareName, std::uint32_t flags)
{
    const std::string firmware(firmwareName);
    if (firmware.empty())
        return fail(Errc::invalid_argument, name_ + ": empty firmware name");
    if (firmware.front() == '/' || firmware.find('\n') != std::string::npos)
        return fail(Errc::invalid_argument, name_ + ": firmware '" + firmware +
                                                "' must be a file name relative to /lib/firmware");

    // The kernel parses `flags` as hex (kstrtol base 16).
    char flagsText[16];
    std::snprintf(flagsText, sizeof flagsText, "%x", static_cast<unsigned>(flags));
    if (auto status = sysfs::writeText(sysfsDir_ + "/flags", flagsText); !status)
        return fail(status.error().context(name_));

    auto written = sysfs::writeText(sysfsDir_ + "/firmware", firmware);
    auto current = state();
    if (!written) {
        Error error = written.error();
        error.context(name_ + ": load '" + firmware + "'");
        if (current)
            return fail(Error(error.code(), error.message() + " (state '" + *current + "')"));
        return fail(std::move(error));
    }
    if (!current)
        return fail(current.error());
    if (*current != "operating")
        return fail(Errc::refused, name_ + ": after loading '" + firmware + "' the state is '" +
                                       *current + "', not 'operating'");
    return ok();
}

} // namespace camhead::hal::linux
