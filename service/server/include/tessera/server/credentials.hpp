// API keys and the admin token: made from the system's random source,
// checked against stored hashes in constant time, so that neither the
// state on disk nor the time an answer takes gives a key away. A key is
// 256 random bits, so a fast hash is enough: nothing short of the key
// itself finds a preimage.
#pragma once

#include <string>
#include <string_view>

namespace tessera::server {

// "tsk_" and 64 hex digits.
std::string make_api_key();

// The key's SHA-256, 64 hex digits: what the server stores.
std::string key_hash(std::string_view key);

// True when `key` hashes to `hash`, compared in constant time.
bool key_matches(std::string_view key, std::string_view hash);

}  // namespace tessera::server
