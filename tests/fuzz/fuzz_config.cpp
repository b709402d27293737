// camheadd --config FILE (JSON object of flag names): camhead::app::parseOptions with the
// input as the config file (firmware/app/options.cpp is compiled into this target; it is
// in no library).
#include "fuzz_common.hpp"

#include "options.hpp"

#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const camhead::fuzz::MemFile file(data, size);
    std::vector<std::string> args{"camheadd", "--config", file.path()};
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    (void)camhead::app::parseOptions(static_cast<int>(args.size()), argv.data());
    return 0;
}
