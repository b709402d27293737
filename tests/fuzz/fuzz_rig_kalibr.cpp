// Rig, kalibr format: camhead::calib::parseKalibrCamchain.
#include "fuzz_common.hpp"

#include "camhead/calib/rig_import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    (void)camhead::calib::parseKalibrCamchain(camhead::fuzz::text(data, size), "fuzz/rig");
    return 0;
}
