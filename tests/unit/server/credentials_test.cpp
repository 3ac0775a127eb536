// API keys: random, stored as hashes, checked against them.
#include "tessera/server/credentials.hpp"

#include <gtest/gtest.h>

#include <set>

namespace tessera::server {
namespace {

TEST(Credentials, KeysAreLongRandomAndDistinct) {
    std::set<std::string> keys;
    for (int i = 0; i < 100; ++i) {
        const auto key = make_api_key();
        EXPECT_EQ(key.rfind("tsk_", 0), 0u);
        EXPECT_EQ(key.size(), 4u + 64u);
        keys.insert(key);
    }
    EXPECT_EQ(keys.size(), 100u);
}

TEST(Credentials, HashIsSha256InHex) {
    // SHA-256("abc"), FIPS 180-2 appendix B.1.
    EXPECT_EQ(key_hash("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Credentials, MatchesOnlyItsOwnHash) {
    const auto key = make_api_key();
    const auto hash = key_hash(key);
    EXPECT_TRUE(key_matches(key, hash));
    EXPECT_FALSE(key_matches(key + "x", hash));
    EXPECT_FALSE(key_matches(key, hash.substr(1)));
    EXPECT_FALSE(key_matches("", hash));
}

}  // namespace
}  // namespace tessera::server
