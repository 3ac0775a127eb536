// The Codec interface and make_codec(), from codec.cpp: what every codec
// shares (header checks, empty planes, spec validation).
#include "tessera/composite/codec.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

const char* const every_spec[] = {
    "raw", "rle", "lz4", "zstd:3", "jpeg:90", "depth16+lz4", "depth24+zstd:1", "depth32+rle"};

std::string make_error(const CodecSpec& spec) {
    try {
        make_codec(spec);
    } catch (const CodecError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Codec, EachCodecSaysWhetherItIsLossless) {
    EXPECT_TRUE(make_codec(parse_codec_spec("raw"))->lossless());
    EXPECT_TRUE(make_codec(parse_codec_spec("rle"))->lossless());
    EXPECT_TRUE(make_codec(parse_codec_spec("lz4"))->lossless());
    EXPECT_TRUE(make_codec(parse_codec_spec("zstd:3"))->lossless());
    EXPECT_FALSE(make_codec(parse_codec_spec("jpeg:100"))->lossless());
    EXPECT_FALSE(make_codec(parse_codec_spec("depth16+lz4"))->lossless());
    EXPECT_FALSE(make_codec(parse_codec_spec("depth24+lz4"))->lossless());
    EXPECT_TRUE(make_codec(parse_codec_spec("depth32+lz4"))->lossless());
}

TEST(Codec, JpegTakesOnlyRgba8AndDepthOnlyFloatDepth) {
    const auto jpeg = make_codec(parse_codec_spec("jpeg:90"));
    EXPECT_TRUE(jpeg->accepts(PlaneFormat::rgba8));
    EXPECT_FALSE(jpeg->accepts(PlaneFormat::rgba32f));
    EXPECT_FALSE(jpeg->accepts(PlaneFormat::depth32f));
    const auto depth = make_codec(parse_codec_spec("depth16+lz4"));
    EXPECT_TRUE(depth->accepts(PlaneFormat::depth32f));
    EXPECT_FALSE(depth->accepts(PlaneFormat::rgba8));
}

TEST(Codec, SettingsOutOfRange) {
    EXPECT_EQ(make_error({.kind = CodecKind::zstd, .level = 0}),
              "codec spec check: zstd level is 0, expected 1 to 22");
    EXPECT_EQ(make_error({.kind = CodecKind::zstd, .level = 23}),
              "codec spec check: zstd level is 23, expected 1 to 22");
    EXPECT_EQ(make_error({.kind = CodecKind::jpeg, .quality = 101}),
              "codec spec check: jpeg quality is 101, expected 1 to 100");
    EXPECT_EQ(make_error({.kind = CodecKind::depth, .bits = 8}),
              "codec spec check: depth bits is 8, expected 16, 24 or 32");
    EXPECT_EQ(make_error({.kind = CodecKind::depth, .bits = 16, .then = CodecKind::jpeg}),
              "codec spec check: depth is followed by jpeg, expected a lossless codec (raw, rle, "
              "lz4, zstd)");
    EXPECT_THAT(make_error({.kind = static_cast<CodecKind>(42)}),
                HasSubstr("codec kind 42 is unknown"));
}

TEST(Codec, EncodeRefusesAPlaneItCannotTake) {
    const auto pixels = frames::random_bytes(16 * 4 * 4, 1);
    const PlaneView plane{{PlaneFormat::rgba32f, 4, 4}, pixels};
    try {
        make_codec(parse_codec_spec("jpeg:90"))->encode(plane);
        FAIL() << "expected CodecError";
    } catch (const CodecError& e) {
        EXPECT_STREQ(e.what(), "jpeg:90 encode: cannot take rgba32f planes");
    }
}

TEST(Codec, EncodeRefusesPixelsOfTheWrongSize) {
    const auto pixels = frames::random_bytes(63, 1);
    const PlaneView plane{{PlaneFormat::rgba8, 4, 4}, pixels};
    try {
        make_codec(parse_codec_spec("lz4"))->encode(plane);
        FAIL() << "expected CodecError";
    } catch (const CodecError& e) {
        EXPECT_STREQ(e.what(),
                     "lz4 encode: pixels of a rgba8 4x4 plane: got 63 bytes, expected 64");
    }
}

TEST(Codec, EmptyPlanesRoundTripWithAnEmptyPayload) {
    for (const char* text : every_spec) {
        const auto codec = make_codec(parse_codec_spec(text));
        const PlaneFormat f =
            codec->accepts(PlaneFormat::rgba8) ? PlaneFormat::rgba8 : PlaneFormat::depth32f;
        for (const PlaneShape shape :
             {PlaneShape{f, 0, 0}, PlaneShape{f, 0, 5}, PlaneShape{f, 7, 0}}) {
            const auto encoded = codec->encode(PlaneView{shape, {}});
            EXPECT_EQ(encoded.size(), encoded_header_size) << text;
            EXPECT_TRUE(codec->decode(encoded, shape).empty()) << text;
        }
    }
}

TEST(Codec, EmptyPlaneWithAPayload) {
    const auto codec = make_codec(parse_codec_spec("rle"));
    const PlaneShape shape{PlaneFormat::rgba8, 0, 3};
    const std::uint8_t extra[] = {1, 2};
    const auto encoded = frames::with_payload(codec->encode(PlaneView{shape, {}}), extra);
    EXPECT_EQ(frames::decode_error(*codec, encoded, shape),
              "rle decode: payload of an empty plane: got 2 bytes, expected 0");
}

TEST(Codec, DecodeRefusesAnotherCodecsEncoding) {
    const auto pixels = frames::rendered_color(8, 8);
    const PlaneView plane{{PlaneFormat::rgba8, 8, 8}, pixels};
    const auto encoded = make_codec(parse_codec_spec("lz4"))->encode(plane);
    EXPECT_EQ(frames::decode_error(*make_codec(parse_codec_spec("zstd:3")), encoded, plane.shape),
              "zstd decode: header names codec lz4, expected zstd");
}

TEST(Codec, DecodeRefusesAnUnexpectedShape) {
    const auto pixels = frames::rendered_color(8, 8);
    const PlaneView plane{{PlaneFormat::rgba8, 8, 8}, pixels};
    const auto codec = make_codec(parse_codec_spec("rle"));
    const auto encoded = codec->encode(plane);
    EXPECT_EQ(frames::decode_error(*codec, encoded, {PlaneFormat::rgba8, 8, 9}),
              "rle decode: header describes a rgba8 8x8 plane, expected rgba8 8x9");
    EXPECT_EQ(frames::decode_error(*codec, encoded, {PlaneFormat::rgba16f, 8, 4}),
              "rle decode: header describes a rgba8 8x8 plane, expected rgba16f 8x4");
}

TEST(Codec, HeaderDeclaringAHugePlaneIsRefusedBeforeAnyAllocation) {
    const auto pixels = frames::rendered_color(8, 8);
    const auto codec = make_codec(parse_codec_spec("lz4"));
    auto encoded = codec->encode(PlaneView{{PlaneFormat::rgba8, 8, 8}, pixels});
    for (int i = 8; i < 16; ++i) encoded[static_cast<std::size_t>(i)] = 0xff;
    EXPECT_EQ(frames::decode_error(*codec, encoded, {PlaneFormat::rgba8, 8, 8}),
              "lz4 decode: header describes a rgba8 4294967295x4294967295 plane, expected rgba8 "
              "8x8");
}

TEST(Codec, DecodeRefusesAnOutputOfTheWrongSize) {
    const auto pixels = frames::rendered_color(8, 8);
    const PlaneView plane{{PlaneFormat::rgba8, 8, 8}, pixels};
    const auto codec = make_codec(parse_codec_spec("raw"));
    std::vector<std::uint8_t> out(255);
    try {
        codec->decode(codec->encode(plane), plane.shape, out);
        FAIL() << "expected CodecError";
    } catch (const CodecError& e) {
        EXPECT_STREQ(e.what(),
                     "raw decode: output for a rgba8 8x8 plane: got 255 bytes, expected 256");
    }
}

TEST(Codec, HeaderErrorsNameTheDecoder) {
    const std::uint8_t garbage[] = {'n', 'o', 't', ' ', 'a', 'n', ' ', 'e', 'n', 'c', 'o', 'd',
                                    'i', 'n', 'g', '.', '.', '.', '.', '.', '.', '.', '.', '.'};
    EXPECT_EQ(frames::decode_error(*make_codec(parse_codec_spec("lz4")), garbage,
                                   {PlaneFormat::rgba8, 1, 1}),
              "lz4 decode: header read: bad magic: expected \"TSPL\"");
    EXPECT_EQ(frames::decode_error(*make_codec(parse_codec_spec("lz4")),
                                   std::span(garbage).first(3), {PlaneFormat::rgba8, 1, 1}),
              "lz4 decode: header read: truncated: got 3 bytes, expected at least 24");
}

TEST(Codec, AReceiverDecodesByTheHeaderAlone) {
    const auto pixels = frames::rendered_color(40, 30);
    const PlaneView plane{{PlaneFormat::rgba8, 40, 30}, pixels};
    for (const char* text : {"raw", "rle", "lz4", "zstd:19"}) {
        const auto encoded = make_codec(parse_codec_spec(text))->encode(plane);
        const auto receiver = make_codec(CodecSpec{.kind = read_header(encoded).codec});
        EXPECT_EQ(receiver->decode(encoded, plane.shape), pixels) << text;
    }
}

}  // namespace
}  // namespace tessera::composite
