// Board file (bsp/<board>/board.json): camhead::board::parseBoard.
#include "fuzz_common.hpp"

#include "camhead/board/board.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    (void)camhead::board::parseBoard(camhead::fuzz::text(data, size), "fuzz/board.json");
    return 0;
}
