#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

class CodecRawRoundTrip : public ::testing::TestWithParam<frames::PlaneCase> {};

TEST_P(CodecRawRoundTrip, IsExactAndCostsOnlyTheHeader) {
    const auto codec = make_codec(parse_codec_spec("raw"));
    const auto& plane = GetParam();
    const auto pixels = plane.make();
    const auto encoded = codec->encode({plane.shape, pixels});
    EXPECT_EQ(encoded.size(), encoded_header_size + pixels.size());
    EXPECT_EQ(codec->decode(encoded, plane.shape), pixels);
}

INSTANTIATE_TEST_SUITE_P(Planes, CodecRawRoundTrip, ::testing::ValuesIn(frames::lossless_cases()),
                         [](const auto& param_info) { return param_info.param.name; });

class CodecRawMalformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("raw"));
    const std::vector<std::uint8_t> pixels = frames::rendered_color(5, 3);
    const PlaneShape shape{PlaneFormat::rgba8, 5, 3};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
};

TEST_F(CodecRawMalformed, TruncatedPayload) {
    EXPECT_EQ(frames::decode_error(*codec, std::span(encoded).first(encoded.size() - 1), shape),
              "raw decode: header read: truncated: header declares 60 payload bytes, got 59");
}

TEST_F(CodecRawMalformed, PayloadOfTheWrongSize) {
    const auto shorter = frames::with_payload(encoded, frames::payload_of(encoded).first(59));
    EXPECT_EQ(frames::decode_error(*codec, shorter, shape),
              "raw decode: payload of 59 bytes, expected 60");
}

TEST_F(CodecRawMalformed, OversizedDeclaredLength) {
    auto bytes = encoded;
    bytes[19] = 0x10;
    EXPECT_EQ(
        frames::decode_error(*codec, bytes, shape),
        "raw decode: header read: truncated: header declares 268435516 payload bytes, got 60");
}

TEST_F(CodecRawMalformed, GarbageIsNotAnEncoding) {
    const auto garbage = frames::random_bytes(84, 5);
    EXPECT_EQ(frames::decode_error(*codec, garbage, shape),
              "raw decode: header read: bad magic: expected \"TSPL\"");
}

}  // namespace
}  // namespace tessera::composite
