// EDID blob (base block + CTA-861 extensions): camhead::output::parseEdid, then every
// query the mode selection makes of a parsed EDID.
#include "fuzz_common.hpp"

#include "camhead/output/edid.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    auto edid = camhead::output::parseEdid(camhead::fuzz::bytes(data, size));
    if (edid) {
        (void)edid->preferred();
        (void)edid->supportsYcbcr444();
        (void)edid->supportsYcbcr422();
        (void)edid->isHdmi();
        (void)edid->modes();
    }
    return 0;
}
