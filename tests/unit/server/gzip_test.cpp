// gzip of message bodies: what goes in comes out, and what is no gzip, or
// inflates past its bound, is refused naming why.
#include "tessera/server/gzip.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

using ::testing::HasSubstr;

std::string refusal(const std::string& data, std::size_t limit) {
    try {
        gunzip(data, limit);
    } catch (const ApiError& e) {
        EXPECT_EQ(e.code(), ApiCode::invalid_argument);
        return e.what();
    }
    return "accepted";
}

TEST(Gzip, WhatGoesInComesOut) {
    std::mt19937 random(7);
    std::string data(300'000, '\0');
    for (auto& c : data) c = static_cast<char>(random() % 16);  // some redundancy
    const std::string packed = gzip(data);
    EXPECT_LT(packed.size(), data.size());
    EXPECT_EQ(packed.substr(0, 2), "\x1f\x8b") << "a gzip header, not zlib's";
    EXPECT_EQ(gunzip(packed, data.size()), data);
    EXPECT_EQ(gunzip(gzip(""), 0), "");
}

TEST(Gzip, RefusesWhatIsNoWholeStreamAndWhatInflatesPastItsBound) {
    const std::string packed = gzip(std::string(100'000, 'a'));
    EXPECT_THAT(refusal("not gzip", 1 << 20), HasSubstr("not a whole gzip stream"));
    EXPECT_THAT(refusal(packed.substr(0, packed.size() / 2), 1 << 20),
                HasSubstr("not a whole gzip stream"));
    EXPECT_THAT(refusal(packed + "x", 1 << 20), HasSubstr("bytes after the end"));
    // A hundred times its own size: bounded by what it holds, not its size.
    EXPECT_THAT(refusal(packed, 99'999), HasSubstr("more than the limit of 99999 bytes"));
}

}  // namespace
}  // namespace tessera::server
