// A firmware version MAJOR.MINOR.PATCH, parsed strictly and ordered numerically.
#include "camhead/update/version.hpp"

#include <charconv>

namespace camhead::update {

Result<Version> Version::parse(std::string_view text)
{
    Version v;
    unsigned* parts[] = {&v.major_, &v.minor_, &v.patch_};
    const char* p = text.data();
    const char* end = text.data() + text.size();
    for (int i = 0; i < 3; ++i) {
        if (i > 0) {
            if (p == end || *p != '.')
                break;
            ++p;
        }
        if (p == end || *p < '0' || *p > '9')
            break;
        auto [next, ec] = std::from_chars(p, end, *parts[i]);
        if (ec != std::errc())
            break;
        p = next;
        if (i == 2 && p == end)
            return v;
    }
    return fail(Errc::parse, "version \"" + std::string(text) + "\" is not MAJOR.MINOR.PATCH");
}

std::string Version::toString() const
{
    return std::to_string(major_) + "." + std::to_string(minor_) + "." + std::to_string(patch_);
}

} // namespace camhead::update
