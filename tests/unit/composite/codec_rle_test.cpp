#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "codec_frames.hpp"
#include "tessera/composite/codec_run_length.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

class CodecRleRoundTrip : public ::testing::TestWithParam<frames::PlaneCase> {};

TEST_P(CodecRleRoundTrip, IsExactAndWithinItsBound) {
    const auto codec = make_codec(parse_codec_spec("rle"));
    const auto& plane = GetParam();
    const auto pixels = plane.make();
    const auto encoded = codec->encode({plane.shape, pixels});
    const std::size_t bpp = bytes_per_pixel(plane.shape.format);
    const std::size_t count = pixels.size() / bpp;
    EXPECT_LE(encoded.size(),
              encoded_header_size + bpp * (4 + run_length::max_encoded_size(count)));
    EXPECT_EQ(codec->decode(encoded, plane.shape), pixels);
}

INSTANTIATE_TEST_SUITE_P(Planes, CodecRleRoundTrip, ::testing::ValuesIn(frames::lossless_cases()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(CodecRle, ClearedPlaneShrinksToAFewRunsPerComponent) {
    const auto codec = make_codec(parse_codec_spec("rle"));
    const std::vector<std::uint8_t> cleared(1280 * 1024 * 4, 0);
    const auto encoded = codec->encode(PlaneView{{PlaneFormat::rgba8, 1280, 1024}, cleared});
    // 1280 * 1024 bytes per component in runs of 130: 10083 tokens of 2 bytes.
    EXPECT_EQ(encoded.size(), encoded_header_size + 4 * (4 + 2 * 10083));
}

TEST(CodecRle, RenderedFrameCompresses) {
    const auto codec = make_codec(parse_codec_spec("rle"));
    const auto pixels = frames::rendered_color(1280, 1024);
    const auto encoded = codec->encode(PlaneView{{PlaneFormat::rgba8, 1280, 1024}, pixels});
    // The background and ground are flat or smooth, the alpha constant; the
    // noisy spheres cover about a fifth of the frame.
    EXPECT_LT(encoded.size(), pixels.size() / 2);
}

class CodecRleMalformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("rle"));
    const std::vector<std::uint8_t> pixels = frames::rendered_color(9, 7);
    const PlaneShape shape{PlaneFormat::rgba8, 9, 7};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
    std::span<const std::uint8_t> payload() const { return frames::payload_of(encoded); }
};

TEST_F(CodecRleMalformed, TruncatedPayload) {
    const auto cut = frames::with_payload(encoded, payload().first(payload().size() - 1));
    const std::size_t last = payload()[12];  // stream 3's length, under 256 at 9x7
    EXPECT_EQ(frames::decode_error(*codec, cut, shape), "rle decode: stream 3 declares " +
                                                            std::to_string(last) + " bytes, got " +
                                                            std::to_string(last - 1));
}

TEST_F(CodecRleMalformed, PayloadShorterThanItsTable) {
    const auto cut = frames::with_payload(encoded, payload().first(15));
    EXPECT_EQ(frames::decode_error(*codec, cut, shape),
              "rle decode: payload of 15 bytes is shorter than its stream table of 16");
}

TEST_F(CodecRleMalformed, OversizedDeclaredStreamLength) {
    std::vector<std::uint8_t> bad(payload().begin(), payload().end());
    bad[3] = 0x7f;  // stream 0 declares over 2 GiB
    EXPECT_THAT(frames::decode_error(*codec, frames::with_payload(encoded, bad), shape),
                HasSubstr("rle decode: stream 0 declares 2130706"));
}

TEST_F(CodecRleMalformed, StreamsOfAPlaneSmallerThanTheHeaderSays) {
    auto bytes = encoded;
    bytes[12] = 8;  // height 7 -> 8: every stream is now one row short
    EXPECT_EQ(frames::decode_error(*codec, bytes, {PlaneFormat::rgba8, 9, 8}),
              "rle decode: run-length stream ends after 63 bytes, expected 72");
}

TEST_F(CodecRleMalformed, TrailingBytesAfterTheStreams) {
    std::vector<std::uint8_t> longer(payload().begin(), payload().end());
    longer.push_back(0);
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, longer), shape),
              "rle decode: payload has 1 trailing bytes after its 4 streams");
}

TEST_F(CodecRleMalformed, Garbage) {
    const auto garbage = frames::random_bytes(payload().size(), 9);
    // Seeded bytes: the first stream length they give is far past the end.
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, garbage), shape),
              "rle decode: stream 0 declares 4118699134 bytes, got " +
                  std::to_string(payload().size() - 16));
}

}  // namespace
}  // namespace tessera::composite
