// An ed25519 secret key (libsodium): generate, save, load, sign.
#include "camhead/update/signing_key.hpp"

#include "camhead/update/sha256.hpp"

#include <sodium.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>

namespace camhead::update {

namespace {

constexpr std::string_view secretTag = "camhead-ed25519-secret-v1 ";
constexpr std::string_view publicTag = "camhead-ed25519-public-v1 ";

Status writeText(const std::filesystem::path& file, const std::string& text, mode_t mode)
{
    std::ofstream out(file, std::ios::trunc);
    if (!out)
        return fail(Errc::io, "cannot write " + file.string());
    out << text;
    out.close();
    if (!out)
        return fail(Errc::io, "cannot write " + file.string());
    ::chmod(file.c_str(), mode);
    return ok();
}

} // namespace

Result<SigningKey> SigningKey::generate()
{
    if (sodium_init() < 0)
        return fail(Errc::unsupported, "libsodium failed to initialise");
    unsigned char pk[crypto_sign_PUBLICKEYBYTES];
    unsigned char sk[crypto_sign_SECRETKEYBYTES];
    crypto_sign_keypair(pk, sk);
    SigningKey key(std::string(reinterpret_cast<const char*>(sk), sizeof sk));
    sodium_memzero(sk, sizeof sk);
    return key;
}

Result<SigningKey> SigningKey::load(const std::filesystem::path& file)
{
    if (sodium_init() < 0)
        return fail(Errc::unsupported, "libsodium failed to initialise");
    std::ifstream in(file);
    if (!in)
        return fail(Errc::not_found, "secret key " + file.string() + ": cannot open");
    std::string line;
    std::getline(in, line);
    std::string raw;
    if (!line.starts_with(secretTag) || !fromHex(line.substr(secretTag.size()), raw) ||
        raw.size() != crypto_sign_SECRETKEYBYTES)
        return fail(Errc::parse, "secret key " + file.string() + ": not a camhead ed25519 secret key "
                                 "(expected \"" + std::string(secretTag) + "<128 hex digits>\")");
    return SigningKey(std::move(raw));
}

Status SigningKey::save(const std::filesystem::path& secretFile,
                        const std::filesystem::path& publicFile) const
{
    if (auto s = writeText(secretFile, std::string(secretTag) + toHex(secret_) + "\n", 0600); !s)
        return s;
    return writeText(publicFile, std::string(publicTag) + toHex(publicKey()) + "\n", 0644);
}

std::string SigningKey::sign(std::string_view message) const
{
    unsigned char sig[crypto_sign_BYTES];
    crypto_sign_detached(sig, nullptr, reinterpret_cast<const unsigned char*>(message.data()),
                         message.size(), reinterpret_cast<const unsigned char*>(secret_.data()));
    return std::string(reinterpret_cast<const char*>(sig), sizeof sig);
}

std::string SigningKey::publicKey() const
{
    return secret_.substr(crypto_sign_SECRETKEYBYTES - crypto_sign_PUBLICKEYBYTES);
}

} // namespace camhead::update
