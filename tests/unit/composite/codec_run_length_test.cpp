#include "tessera/composite/codec_run_length.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "codec_frames.hpp"
#include "tessera/composite/codec.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::vector<std::uint8_t> encoded(const std::vector<std::uint8_t>& bytes) {
    std::vector<std::uint8_t> out;
    run_length::encode(bytes.data(), bytes.size(), 1, out);
    return out;
}

std::vector<std::uint8_t> decoded(const std::vector<std::uint8_t>& stream, std::size_t count) {
    std::vector<std::uint8_t> out(count);
    run_length::decode(stream, out.data(), count, 1, "test");
    return out;
}

std::string decode_error(const std::vector<std::uint8_t>& stream, std::size_t count) {
    try {
        decoded(stream, count);
    } catch (const CodecError& e) {
        return e.what();
    }
    return "no error";
}

TEST(CodecRunLength, RunOfThreeOrMoreIsOneToken) {
    EXPECT_EQ(encoded({7, 7, 7}), (std::vector<std::uint8_t>{128, 7}));
    EXPECT_EQ(encoded(std::vector<std::uint8_t>(130, 9)), (std::vector<std::uint8_t>{255, 9}));
}

TEST(CodecRunLength, RunsLongerThan130Split) {
    EXPECT_EQ(encoded(std::vector<std::uint8_t>(133, 9)),
              (std::vector<std::uint8_t>{255, 9, 128, 9}));
}

TEST(CodecRunLength, RunOfTwoStaysLiteral) {
    EXPECT_EQ(encoded({1, 1, 2}), (std::vector<std::uint8_t>{2, 1, 1, 2}));
}

TEST(CodecRunLength, LiteralsEndWhereARunStarts) {
    EXPECT_EQ(encoded({1, 2, 5, 5, 5, 5}), (std::vector<std::uint8_t>{1, 1, 2, 129, 5}));
}

TEST(CodecRunLength, NoiseStaysWithinTheBound) {
    const auto noise = frames::random_bytes(10000, 3);
    const auto stream = encoded(noise);
    EXPECT_LE(stream.size(), run_length::max_encoded_size(noise.size()));
    EXPECT_EQ(decoded(stream, noise.size()), noise);
}

TEST(CodecRunLength, StridedRoundTripTouchesOnlyItsComponent) {
    const auto pixels = frames::rendered_color(37, 29);
    std::vector<std::uint8_t> stream;
    run_length::encode(pixels.data() + 2, pixels.size() / 4, 4, stream);
    std::vector<std::uint8_t> out(pixels.size(), 0x55);
    run_length::decode(stream, out.data() + 2, pixels.size() / 4, 4, "test");
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        EXPECT_EQ(out[i], i % 4 == 2 ? pixels[i] : 0x55) << "byte " << i;
    }
}

TEST(CodecRunLength, StreamEndingEarly) {
    EXPECT_EQ(decode_error({128, 7}, 4),
              "test decode: run-length stream ends after 3 bytes, expected 4");
}

TEST(CodecRunLength, TokenOverrunningThePlane) {
    EXPECT_EQ(decode_error({255, 7}, 4),
              "test decode: run-length token of 130 bytes at offset 0 overruns the plane: 4 bytes "
              "left");
}

TEST(CodecRunLength, TruncatedLiteral) {
    EXPECT_EQ(decode_error({3, 1, 2}, 4),
              "test decode: run-length stream truncated at offset 1: token needs 4 bytes, got 2");
    EXPECT_THAT(decode_error({128}, 3), HasSubstr("token needs 1 bytes, got 0"));
}

TEST(CodecRunLength, TrailingBytes) {
    EXPECT_EQ(decode_error({128, 7, 0, 1}, 3),
              "test decode: run-length stream has 2 trailing bytes after the plane's 3");
}

}  // namespace
}  // namespace tessera::composite
