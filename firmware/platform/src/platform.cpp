// Choosing the platform of a board.
#include "camhead/platform/platform.hpp"

#include <cctype>

#include "camhead/platform/emu_head.hpp"
#include "camhead/platform/linux_platform.hpp"

namespace camhead::platform {

std::vector<std::string> Platform::windowNames() const
{
    std::vector<std::string> names;
    for (const auto& instance : design_.instances)
        names.emplace_back(instance.name);
    return names;
}

Result<std::unique_ptr<Platform>> openPlatform(const board::Board& board)
{
    return openPlatform(board, EmuOptions{});
}

Result<std::unique_ptr<Platform>> openPlatform(const board::Board& board, const EmuOptions& emu)
{
    if (board.emulated) {
        auto head = EmuHead::create(board, emu);
        if (!head)
            return fail(head.error());
        return std::unique_ptr<Platform>(std::move(*head));
    }
    auto platform = LinuxPlatform::open(board);
    if (!platform)
        return fail(platform.error());
    return std::unique_ptr<Platform>(std::move(*platform));
}

std::string i2cRecoveryLine(const std::string& bus)
{
    std::string name;
    for (char c : bus)
        name += c == '-' ? '_' : char(std::toupper(static_cast<unsigned char>(c)));
    return name + "_SCL";
}

} // namespace camhead::platform
