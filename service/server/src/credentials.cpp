#include "tessera/server/credentials.hpp"

#include <sodium.h>

#include <array>
#include <stdexcept>

namespace tessera::server {

namespace {

void ensure_sodium() {
    // Safe to call from any thread, any number of times.
    if (sodium_init() < 0) throw std::runtime_error("credentials: libsodium cannot initialize");
}

template <std::size_t N>
std::string hex(const std::array<unsigned char, N>& bytes) {
    std::string out(2 * N + 1, '\0');
    sodium_bin2hex(out.data(), out.size(), bytes.data(), bytes.size());
    out.pop_back();
    return out;
}

}  // namespace

std::string make_api_key() {
    ensure_sodium();
    std::array<unsigned char, 32> bytes{};
    randombytes_buf(bytes.data(), bytes.size());
    return "tsk_" + hex(bytes);
}

std::string key_hash(std::string_view key) {
    ensure_sodium();
    std::array<unsigned char, crypto_hash_sha256_BYTES> digest{};
    crypto_hash_sha256(digest.data(), reinterpret_cast<const unsigned char*>(key.data()),
                       key.size());
    return hex(digest);
}

bool key_matches(std::string_view key, std::string_view hash) {
    const std::string computed = key_hash(key);
    return hash.size() == computed.size() &&
           sodium_memcmp(computed.data(), hash.data(), computed.size()) == 0;
}

}  // namespace tessera::server
