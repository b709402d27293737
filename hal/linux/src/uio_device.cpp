// UIO discovery through sysfs, plus the map and interrupt of the device found.
#include "camhead/hal/linux/uio_device.hpp"

#include "sysfs.hpp"

#include <algorithm>
#include <charconv>
#include <fcntl.h>
#include <filesystem>
#include <limits>
#include <system_error>
#include <vector>

namespace camhead::hal::linux {

namespace {

// "uio12" -> 12; anything else is not a UIO device directory.
std::optional<unsigned> uioIndex(std::string_view entry)
{
    if (!entry.starts_with("uio") || entry.size() == 3)
        return std::nullopt;
    unsigned index = 0;
    const char* end = entry.data() + entry.size();
    const auto [ptr, ec] = std::from_chars(entry.data() + 3, end, index);
    if (ec != std::errc() || ptr != end)
        return std::nullopt;
    return index;
}

Result<std::vector<unsigned>> listDevices(const std::string& sysfsRoot)
{
    std::error_code ec;
    std::filesystem::directory_iterator it(sysfsRoot, ec);
    if (ec)
        return fail(ec == std::errc::no_such_file_or_directory ? Errc::not_found : Errc::io,
                    "uio: cannot list " + sysfsRoot + ": " + ec.message());
    std::vector<unsigned> indices;
    for (; it != std::filesystem::directory_iterator(); it.increment(ec)) {
        if (auto index = uioIndex(it->path().filename().native()))
            indices.push_back(*index);
    }
    if (ec)
        return fail(Errc::io, "uio: cannot list " + sysfsRoot + ": " + ec.message());
    std::sort(indices.begin(), indices.end());
    return indices;
}

Result<UioMap> readMap(const std::string& mapDir)
{
    UioMap map;
    struct Field {
        const char* file;
        std::uint64_t* value;
    };
    for (const Field& field :
         {Field{"addr", &map.address}, Field{"size", &map.size}, Field{"offset", &map.offset}}) {
        auto value = sysfs::readU64(mapDir + "/" + field.file);
        if (!value)
            return fail(value.error().context("uio"));
        *field.value = *value;
    }
    if (map.size == 0 || map.offset >= map.size)
        return fail(Errc::parse, "uio: " + mapDir + ": offset " + hex(map.offset) +
                                     " does not leave any of the " + hex(map.size) +
                                     " bytes of the map");
    return map;
}

} // namespace

Result<UioInfo> UioDevice::find(std::string_view name, const UioPaths& paths)
{
    auto indices = listDevices(paths.sysfsRoot);
    if (!indices)
        return fail(indices.error());

    std::vector<unsigned> matches;
    for (unsigned index : *indices) {
        const std::string dir = paths.sysfsRoot + "/uio" + std::to_string(index);
        auto deviceName = sysfs::readTrimmed(dir + "/name");
        // A device that vanished between listing and reading is not a match.
        if (!deviceName && deviceName.error().code() == Errc::not_found)
            continue;
        if (!deviceName)
            return fail(deviceName.error().context("uio"));
        if (*deviceName == name)
            matches.push_back(index);
    }
    if (matches.empty())
        return fail(Errc::not_found,
                    "uio: no device named '" + std::string(name) + "' under " + paths.sysfsRoot);
    if (matches.size() > 1) {
        std::string list;
        for (unsigned index : matches)
            list += (list.empty() ? "uio" : ", uio") + std::to_string(index);
        return fail(Errc::invalid_argument, "uio: " + std::to_string(matches.size()) +
                                                " devices are named '" + std::string(name) + "' (" +
                                                list + "); give the nodes distinct names");
    }

    UioInfo found;
    found.name = std::string(name);
    found.index = matches.front();
    const std::string device = "uio" + std::to_string(found.index);
    found.sysfsPath = paths.sysfsRoot + "/" + device;
    found.devicePath = paths.devRoot + "/" + device;
    const std::string map0 = found.sysfsPath + "/maps/map0";
    std::error_code ec;
    if (std::filesystem::exists(map0, ec)) {
        auto map = readMap(map0);
        if (!map)
            return fail(map.error());
        found.map0 = *map;
    }
    return found;
}

Result<std::unique_ptr<UioDevice>> UioDevice::open(std::string_view name, const UioPaths& paths)
{
    auto found = find(name, paths);
    if (!found)
        return fail(found.error());
    auto fd = UniqueFd::open(found->devicePath, O_RDWR | O_CLOEXEC, "uio");
    if (!fd)
        return fail(fd.error());
    return std::unique_ptr<UioDevice>(new UioDevice(std::move(*found), std::move(*fd)));
}

Result<std::unique_ptr<UioWindow>> UioDevice::mapWindow() const
{
    if (!info_.map0)
        return fail(Errc::not_found,
                    "uio: " + info_.name + " (" + info_.devicePath + ") has no memory map");
    const UioMap& map = *info_.map0;
    if (map.size > std::numeric_limits<std::size_t>::max())
        return fail(Errc::invalid_argument, "uio: " + info_.name + ": map0 of " + hex(map.size) +
                                                " bytes does not fit the address space");
    if (map.offset >= MappedRegion::pageSize())
        return fail(Errc::parse, "uio: " + info_.name + ": map0 offset " + hex(map.offset) +
                                     " is not within the first page");
    const auto offset = static_cast<std::size_t>(map.offset);
    if (offset % 4 != 0)
        return fail(Errc::unaligned, "uio: " + info_.name + ": map0 offset " + hex(map.offset) +
                                         " is not 32-bit aligned");
    // Map index N lives at file offset N * page size, so map0 is page 0. The
    // kernel maps whole pages from the page-aligned `addr`; the registers
    // begin `offset` bytes in, which MappedRegion handles as an unaligned
    // file offset within page 0.
    auto registers = MappedRegion::map(
        fd_.get(), offset, static_cast<std::size_t>(map.size) - offset, "uio: " + info_.devicePath);
    if (!registers)
        return fail(registers.error());
    return std::make_unique<UioWindow>(info_.name, std::move(*registers), map.address + map.offset);
}

Result<std::unique_ptr<UioEvent>> UioDevice::openEvent() const
{
    auto fd = fd_.duplicate("uio: " + info_.devicePath);
    if (!fd)
        return fail(fd.error());
    return std::make_unique<UioEvent>(info_.name, std::move(*fd));
}

} // namespace camhead::hal::linux
