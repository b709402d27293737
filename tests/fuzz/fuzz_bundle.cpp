// Firmware bundle: the ustar reader (camhead::update::TarReader), then the bundle checks
// behind the signature (camhead::update::Bundle::fromArchive). The fuzzer cannot sign,
// so an archive whose first entry is manifest.json gets its manifest.sig replaced by
// this run's own signature before fromArchive sees it: the payload and manifest
// checks run on every such input, not only on the few with a valid signature.
#include "fuzz_common.hpp"

#include "camhead/update/bundle.hpp"
#include "camhead/update/signing_key.hpp"
#include "camhead/update/tar_reader.hpp"
#include "camhead/update/tar_writer.hpp"
#include "camhead/update/verify_key.hpp"

#include <cstdlib>

using namespace camhead;
using namespace camhead::update;

namespace {

struct Keys {
    SigningKey signing;
    VerifyKey verify;
};

const Keys& keys()
{
    static const Keys k = [] {
        auto s = SigningKey::generate();
        if (!s)
            std::abort();
        auto v = VerifyKey::fromRaw(s->publicKey());
        if (!v)
            std::abort();
        return Keys{std::move(*s), std::move(*v)};
    }();
    return k;
}

std::string hex(const std::string& raw)
{
    static const char digits[] = "0123456789abcdef";
    std::string out;
    for (const unsigned char c : raw) {
        out += digits[c >> 4];
        out += digits[c & 15];
    }
    return out;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string archive = fuzz::text(data, size);
    (void)Bundle::fromArchive(archive, "fuzz.bundle", keys().verify);
    auto entries = TarReader::read(archive, "fuzz.bundle");
    if (!entries || entries->empty() || (*entries)[0].name != Bundle::manifestName)
        return 0;
    TarWriter tar;
    if (!tar.add(Bundle::manifestName, (*entries)[0].data, (*entries)[0].mode))
        return 0;
    if (!tar.add(Bundle::signatureName, hex(keys().signing.sign((*entries)[0].data)) + "\n"))
        return 0;
    for (std::size_t i = 1; i < entries->size(); ++i) {
        const TarEntry& e = (*entries)[i];
        if (e.name == Bundle::signatureName)
            continue;
        if (!tar.add(e.name, e.data, e.mode))
            return 0;
    }
    (void)Bundle::fromArchive(tar.finish(), "fuzz.bundle", keys().verify);
    return 0;
}
