// Rig, surround360 format: camhead::calib::parseSurround360Rig.
#include "fuzz_common.hpp"

#include "camhead/calib/rig_import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    (void)camhead::calib::parseSurround360Rig(camhead::fuzz::text(data, size), "fuzz/rig");
    return 0;
}
