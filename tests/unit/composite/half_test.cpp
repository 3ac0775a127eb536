#include "tessera/composite/half.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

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

// Odd counts leave a tail after the blocks of eight; NaNs and infinities
// fall inside blocks.
TEST(Half, RowsConvertBitForBitAsTheScalarFunctions) {
    std::vector<std::uint16_t> every(0x10000 + 5);
    for (std::size_t i = 0; i < every.size(); ++i) every[i] = static_cast<std::uint16_t>(i * 7);
    std::vector<float> floats(every.size());
    half_to_float_row(reinterpret_cast<const std::uint8_t*>(every.data()), floats.data(),
                      every.size());
    for (std::size_t i = 0; i < every.size(); ++i) {
        ASSERT_EQ(std::bit_cast<std::uint32_t>(floats[i]),
                  std::bit_cast<std::uint32_t>(half_to_float(every[i])))
            << std::hex << every[i];
    }
    std::mt19937 rng(20261214);
    std::uniform_int_distribution<std::uint32_t> any;
    std::vector<float> values(1'000'003);
    for (float& v : values) v = std::bit_cast<float>(any(rng));
    values[9] = std::numeric_limits<float>::infinity();
    values[10] = std::numeric_limits<float>::quiet_NaN();
    values[11] = 65520.f;
    values[12] = std::ldexp(1.f, -24);
    // An unaligned destination: halves sit at any offset inside pixels.
    std::vector<std::uint8_t> halves(2 * values.size() + 1);
    float_to_half_row(values.data(), halves.data() + 1, values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
        std::uint16_t h;
        std::memcpy(&h, halves.data() + 1 + 2 * i, 2);
        ASSERT_EQ(h, float_to_half(values[i])) << values[i];
    }
    std::vector<float> back(values.size());
    half_to_float_row(halves.data() + 1, back.data(), values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
        std::uint16_t h;
        std::memcpy(&h, halves.data() + 1 + 2 * i, 2);
        ASSERT_EQ(std::bit_cast<std::uint32_t>(back[i]),
                  std::bit_cast<std::uint32_t>(half_to_float(h)));
    }
}

}  // namespace
}  // namespace tessera::composite
