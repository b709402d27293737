// Rig, camhead format: camhead::calib::parseCamheadRig.
#include "fuzz_common.hpp"

#include "camhead/calib/rig_import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    (void)camhead::calib::parseCamheadRig(camhead::fuzz::text(data, size), "fuzz/rig");
    return 0;
}
