#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

class CodecZstdRoundTrip : public ::testing::TestWithParam<frames::PlaneCase> {};

TEST_P(CodecZstdRoundTrip, IsExactAtLowMiddleAndHighLevels) {
    const auto& plane = GetParam();
    const auto pixels = plane.make();
    for (const char* text : {"zstd:1", "zstd:9", "zstd:19"}) {
        const auto codec = make_codec(parse_codec_spec(text));
        EXPECT_EQ(codec->decode(codec->encode({plane.shape, pixels}), plane.shape), pixels) << text;
    }
}

INSTANTIATE_TEST_SUITE_P(Planes, CodecZstdRoundTrip, ::testing::ValuesIn(frames::lossless_cases()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(CodecZstd, HigherLevelsAreNoLargerOnARenderedFrame) {
    const auto pixels = frames::rendered_color(320, 256);
    const PlaneView plane{{PlaneFormat::rgba8, 320, 256}, pixels};
    const auto size = [&](const char* text) {
        return make_codec(parse_codec_spec(text))->encode(plane).size();
    };
    EXPECT_LE(size("zstd:19"), size("zstd:3"));
    EXPECT_LE(size("zstd:3"), size("zstd:1"));
}

class CodecZstdMalformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("zstd:3"));
    const std::vector<std::uint8_t> pixels = frames::rendered_color(64, 48);
    const PlaneShape shape{PlaneFormat::rgba8, 64, 48};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
    std::span<const std::uint8_t> payload() const { return frames::payload_of(encoded); }
};

TEST_F(CodecZstdMalformed, TruncatedFrame) {
    const auto cut = frames::with_payload(encoded, payload().first(payload().size() - 3));
    EXPECT_THAT(frames::decode_error(*codec, cut, shape),
                HasSubstr("zstd decode: malformed zstd frame: "));
}

TEST_F(CodecZstdMalformed, FrameOfAnotherSize) {
    const auto small = codec->encode(
        PlaneView{{PlaneFormat::rgba8, 64, 47}, std::span(pixels).first(64 * 47 * 4)});
    const auto bytes = frames::with_payload(encoded, frames::payload_of(small));
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "zstd decode: zstd frame declares 12032 bytes, expected 12288");
}

TEST_F(CodecZstdMalformed, OversizedDeclaredContentSize) {
    // A single-segment frame claiming 1 TiB of content, then one empty raw
    // block: refused by its declared size, before anything is sized by it.
    const std::uint8_t frame[] = {0x28, 0xb5, 0x2f, 0xfd, 0xe0, 0, 0, 0, 0, 0, 1, 0, 0, 0x01, 0, 0};
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, frame), shape),
              "zstd decode: zstd frame declares 1099511627776 bytes, expected 12288");
}

TEST_F(CodecZstdMalformed, OversizedDeclaredLength) {
    auto bytes = encoded;
    bytes[20] = 0x01;
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "zstd decode: header read: truncated: header declares " +
                  std::to_string((std::uint64_t{1} << 32) + payload().size()) +
                  " payload bytes, got " + std::to_string(payload().size()));
}

TEST_F(CodecZstdMalformed, GarbageIsNotAFrame) {
    const auto garbage = frames::random_bytes(payload().size(), 4);
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, garbage), shape),
              "zstd decode: payload is not a zstd frame");
}

TEST_F(CodecZstdMalformed, FrameWithoutItsContentSize) {
    // A bare zstd frame magic and a header with no content size field.
    const std::uint8_t frame[] = {0x28, 0xb5, 0x2f, 0xfd, 0x00, 0x58, 0x01, 0x00, 0x00};
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, frame), shape),
              "zstd decode: zstd frame does not declare its size, expected 12288 bytes");
}

}  // namespace
}  // namespace tessera::composite
