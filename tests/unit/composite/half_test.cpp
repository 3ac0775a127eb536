#include "tessera/composite/half.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace tessera::composite {
namespace {

// GCC's _Float16 converts in software on baseline x86-64 and serves as the
// reference: IEEE conversions, round to nearest even.
std::uint16_t reference_half(float f) {
    return std::bit_cast<std::uint16_t>(static_cast<_Float16>(f));
}
float reference_float(std::uint16_t h) { return static_cast<float>(std::bit_cast<_Float16>(h)); }

TEST(Half, EveryHalfConvertsToTheSameFloatAsTheReference) {
    for (std::uint32_t h = 0; h <= 0xffff; ++h) {
        const auto bits = static_cast<std::uint16_t>(h);
        const float ours = half_to_float(bits);
        const float theirs = reference_float(bits);
        if (std::isnan(theirs)) {
            EXPECT_TRUE(std::isnan(ours)) << std::hex << h;
        } else {
            EXPECT_EQ(std::bit_cast<std::uint32_t>(ours), std::bit_cast<std::uint32_t>(theirs))
                << std::hex << h;
        }
    }
}

TEST(Half, EveryHalfSurvivesARoundTrip) {
    for (std::uint32_t h = 0; h <= 0xffff; ++h) {
        const auto bits = static_cast<std::uint16_t>(h);
        if (std::isnan(half_to_float(bits))) continue;
        EXPECT_EQ(float_to_half(half_to_float(bits)), bits) << std::hex << h;
    }
}

TEST(Half, RandomFloatsRoundLikeTheReference) {
    std::mt19937 rng(20261213);
    std::uniform_int_distribution<std::uint32_t> any;
    for (int i = 0; i < 1'000'000; ++i) {
        const float f = std::bit_cast<float>(any(rng));
        if (std::isnan(f)) {
            EXPECT_TRUE(std::isnan(half_to_float(float_to_half(f))));
            continue;
        }
        ASSERT_EQ(float_to_half(f), reference_half(f)) << f;
    }
}

TEST(Half, TiesRoundToEvenAndOverflowGivesInfinity) {
    // 1 + 2^-11 lies halfway between 1 and the next half, 1 + 2^-10.
    EXPECT_EQ(float_to_half(1.f + std::ldexp(1.f, -11)), 0x3c00);
    EXPECT_EQ(float_to_half(1.f + 3.f * std::ldexp(1.f, -11)), 0x3c02);
    EXPECT_EQ(float_to_half(65520.f), 0x7c00);
    EXPECT_EQ(float_to_half(-std::numeric_limits<float>::infinity()), 0xfc00);
    EXPECT_EQ(float_to_half(-0.f), 0x8000);
}

}  // namespace
}  // namespace tessera::composite
