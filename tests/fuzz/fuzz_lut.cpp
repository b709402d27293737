// LUT file (fpga-bitstreams/panohead/lut-format.md): camhead::lut::parseLut.
#include "fuzz_common.hpp"

#include "camhead/lut/lut_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    (void)camhead::lut::parseLut(camhead::fuzz::bytes(data, size), "fuzz.lut");
    return 0;
}
