#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <lz4.h>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

class CodecLz4RoundTrip : public ::testing::TestWithParam<frames::PlaneCase> {};

TEST_P(CodecLz4RoundTrip, IsExact) {
    const auto codec = make_codec(parse_codec_spec("lz4"));
    const auto& plane = GetParam();
    const auto pixels = plane.make();
    EXPECT_EQ(codec->decode(codec->encode({plane.shape, pixels}), plane.shape), pixels);
}

INSTANTIATE_TEST_SUITE_P(Planes, CodecLz4RoundTrip, ::testing::ValuesIn(frames::lossless_cases()),
                         [](const auto& param_info) { return param_info.param.name; });

class CodecLz4Malformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("lz4"));
    const std::vector<std::uint8_t> pixels = frames::rendered_color(64, 48);
    const PlaneShape shape{PlaneFormat::rgba8, 64, 48};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
    std::span<const std::uint8_t> payload() const { return frames::payload_of(encoded); }
};

TEST_F(CodecLz4Malformed, TruncatedBlock) {
    const auto cut = frames::with_payload(encoded, payload().first(payload().size() / 2));
    EXPECT_EQ(
        frames::decode_error(*codec, cut, shape),
        "lz4 decode: malformed lz4 block of " + std::to_string(payload().size() / 2) + " bytes");
}

TEST_F(CodecLz4Malformed, BlockOfASmallerPlane) {
    const auto small = codec->encode(
        PlaneView{{PlaneFormat::rgba8, 64, 47}, std::span(pixels).first(64 * 47 * 4)});
    const auto bytes = frames::with_payload(encoded, frames::payload_of(small));
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "lz4 decode: block decodes to 12032 bytes, expected 12288");
}

TEST_F(CodecLz4Malformed, BlockOfALargerPlaneNeverWritesPastTheOutput) {
    const auto big_pixels = frames::rendered_color(64, 49);
    const auto big = codec->encode(PlaneView{{PlaneFormat::rgba8, 64, 49}, big_pixels});
    const auto bytes = frames::with_payload(encoded, frames::payload_of(big));
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "lz4 decode: malformed lz4 block of " + std::to_string(big.size() - 24) + " bytes");
}

TEST_F(CodecLz4Malformed, PayloadLargerThanAnyEncodingOfThePlane) {
    const auto huge = frames::random_bytes(
        static_cast<std::size_t>(LZ4_compressBound(static_cast<int>(pixels.size()))) + 1, 3);
    EXPECT_THAT(frames::decode_error(*codec, frames::with_payload(encoded, huge), shape),
                HasSubstr("bytes, expected at most 12352 for a plane of 12288"));
}

TEST_F(CodecLz4Malformed, OversizedDeclaredLength) {
    auto bytes = encoded;
    bytes[23] = 0x80;
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "lz4 decode: header read: truncated: header declares " +
                  std::to_string((std::uint64_t{1} << 63) + payload().size()) +
                  " payload bytes, got " + std::to_string(payload().size()));
}

TEST_F(CodecLz4Malformed, Garbage) {
    const auto garbage = frames::random_bytes(payload().size(), 4);
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, garbage), shape),
              "lz4 decode: malformed lz4 block of " + std::to_string(garbage.size()) + " bytes");
}

}  // namespace
}  // namespace tessera::composite
