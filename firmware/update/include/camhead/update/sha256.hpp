// SHA-256 digests (libsodium), printed as lower-case hex.
#pragma once

#include <string>
#include <string_view>

namespace camhead::update {

class Sha256 {
public:
    // The hex digest of a whole buffer.
    static std::string hexOf(std::string_view data);
};

// Lower-case hex of raw bytes, and back (std::nullopt-free: empty on bad input).
std::string toHex(std::string_view bytes);
bool fromHex(std::string_view hex, std::string& bytes);

} // namespace camhead::update
