// parse_codec_spec() and to_string(CodecSpec), from codec_spec.cpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tessera/composite/codec.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::string parse_error(std::string_view text) {
    try {
        parse_codec_spec(text);
    } catch (const CodecError& e) {
        return e.what();
    }
    return "no error";
}

TEST(CodecSpec, ParsesEveryForm) {
    EXPECT_EQ(parse_codec_spec("raw").kind, CodecKind::raw);
    EXPECT_EQ(parse_codec_spec("rle").kind, CodecKind::rle);
    EXPECT_EQ(parse_codec_spec("lz4").kind, CodecKind::lz4);
    const CodecSpec zstd = parse_codec_spec("zstd:19");
    EXPECT_EQ(zstd.kind, CodecKind::zstd);
    EXPECT_EQ(zstd.level, 19);
    const CodecSpec jpeg = parse_codec_spec("jpeg:75");
    EXPECT_EQ(jpeg.kind, CodecKind::jpeg);
    EXPECT_EQ(jpeg.quality, 75);
    const CodecSpec depth = parse_codec_spec("depth24+zstd:5");
    EXPECT_EQ(depth.kind, CodecKind::depth);
    EXPECT_EQ(depth.bits, 24);
    EXPECT_EQ(depth.then, CodecKind::zstd);
    EXPECT_EQ(depth.level, 5);
}

TEST(CodecSpec, TextRoundTrips) {
    for (const char* text : {"raw", "rle", "lz4", "zstd:1", "zstd:22", "jpeg:90", "depth16+lz4",
                             "depth24+zstd:3", "depth32+rle", "depth16+raw"}) {
        EXPECT_EQ(to_string(parse_codec_spec(text)), text);
    }
}

TEST(CodecSpec, TheNameOfAMadeCodecIsItsSpec) {
    for (const char* text : {"raw", "rle", "lz4", "zstd:7", "jpeg:50", "depth24+lz4"}) {
        EXPECT_EQ(make_codec(parse_codec_spec(text))->name(), text);
    }
}

TEST(CodecSpec, SettingsAreNeverImplied) {
    EXPECT_EQ(parse_error("zstd"),
              "codec spec parse: \"zstd\": zstd needs its level, expected e.g. \"zstd:3\"");
    EXPECT_EQ(parse_error("jpeg"),
              "codec spec parse: \"jpeg\": jpeg needs its quality, expected e.g. \"jpeg:90\"");
    EXPECT_EQ(parse_error("depth16"),
              "codec spec parse: \"depth16\": depth needs the codec that follows it, expected "
              "e.g. \"depth16+lz4\"");
}

TEST(CodecSpec, UnknownCodec) {
    EXPECT_THAT(parse_error("png"), HasSubstr("unknown codec \"png\", expected raw, rle, lz4"));
    EXPECT_THAT(parse_error("depth16+png"), HasSubstr("unknown codec \"png\""));
}

TEST(CodecSpec, SettingThatIsNotANumber) {
    EXPECT_EQ(parse_error("zstd:fast"),
              "codec spec parse: \"zstd:fast\": zstd level \"fast\" is not a number");
    EXPECT_EQ(parse_error("jpeg:9x"),
              "codec spec parse: \"jpeg:9x\": jpeg quality \"9x\" is not a number");
    EXPECT_EQ(parse_error("depthX+lz4"),
              "codec spec parse: \"depthX+lz4\": depth bits \"X\" is not a number");
}

TEST(CodecSpec, SettingOnACodecWithout) {
    EXPECT_EQ(parse_error("lz4:9"),
              "codec spec parse: \"lz4:9\": lz4 takes no setting, got \":9\"");
}

}  // namespace
}  // namespace tessera::composite
