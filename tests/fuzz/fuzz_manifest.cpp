// Bundle manifest (manifest.json): camhead::update::BundleManifest::parse, and the
// JSON it writes back parses again.
#include "fuzz_common.hpp"

#include "camhead/update/bundle_manifest.hpp"

#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using camhead::update::BundleManifest;
    auto manifest = BundleManifest::parse(camhead::fuzz::text(data, size), "fuzz/manifest.json");
    if (manifest && !BundleManifest::parse(manifest->toJson(), "fuzz/again.json"))
        std::abort();
    return 0;
}
