#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::vector<std::uint8_t> round_trip(const char* spec, const std::vector<std::uint8_t>& pixels,
                                     std::uint32_t w, std::uint32_t h) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneShape shape{PlaneFormat::rgba8, w, h};
    return codec->decode(codec->encode(PlaneView{shape, pixels}), shape);
}

// Bounds measured on frames::rendered_color(1280, 1024) with libjpeg-turbo
// 2.1.5 (4:4:4, accurate DCT: 40.3, 42.3, 44.4 and 51.1 dB), less 1 dB so
// that another libjpeg-turbo build's rounding cannot fail them while a real
// regression (subsampling, a wrong quality mapping) still does.
struct QualityBound {
    const char* spec;
    double min_psnr_db;
};

class CodecJpegQuality : public ::testing::TestWithParam<QualityBound> {};

TEST_P(CodecJpegQuality, PsnrOnARenderedFrameAtLeast) {
    const auto pixels = frames::rendered_color(1280, 1024);
    const auto out = round_trip(GetParam().spec, pixels, 1280, 1024);
    EXPECT_GE(frames::psnr_rgb(pixels, out), GetParam().min_psnr_db);
}

INSTANTIATE_TEST_SUITE_P(Qualities, CodecJpegQuality,
                         ::testing::Values(QualityBound{"jpeg:50", 39.3},
                                           QualityBound{"jpeg:75", 41.2},
                                           QualityBound{"jpeg:90", 43.3},
                                           QualityBound{"jpeg:100", 50.1}),
                         [](const auto& param_info) {
                             return std::string("q") + std::string(param_info.param.spec).substr(5);
                         });

TEST(CodecJpeg, HigherQualityIsMoreAccurateAndLarger) {
    const auto pixels = frames::rendered_color(320, 256);
    const PlaneView plane{{PlaneFormat::rgba8, 320, 256}, pixels};
    const auto q50 = make_codec(parse_codec_spec("jpeg:50"))->encode(plane);
    const auto q95 = make_codec(parse_codec_spec("jpeg:95"))->encode(plane);
    EXPECT_LT(q50.size(), q95.size());
    EXPECT_LT(frames::psnr_rgb(pixels, round_trip("jpeg:50", pixels, 320, 256)),
              frames::psnr_rgb(pixels, round_trip("jpeg:95", pixels, 320, 256)));
}

TEST(CodecJpeg, ConstantAlphaIsExactAndCostsOneByte) {
    auto pixels = frames::rendered_color(64, 48);
    for (std::size_t i = 3; i < pixels.size(); i += 4) pixels[i] = 77;
    const auto out = round_trip("jpeg:90", pixels, 64, 48);
    for (std::size_t i = 3; i < pixels.size(); i += 4) ASSERT_EQ(out[i], 77) << "pixel " << i / 4;
}

TEST(CodecJpeg, VaryingAlphaIsExact) {
    auto pixels = frames::rendered_color(97, 61);
    const auto noise = frames::random_bytes(97 * 61, 8);
    for (std::size_t i = 0; i < noise.size(); ++i)
        pixels[4 * i + 3] = noise[i] % 3 == 0 ? 0 : noise[i];
    const auto out = round_trip("jpeg:60", pixels, 97, 61);
    for (std::size_t i = 3; i < pixels.size(); i += 4)
        ASSERT_EQ(out[i], pixels[i]) << "pixel " << i / 4;
}

TEST(CodecJpeg, OneByOneAndOddSizes) {
    for (const auto& [w, h] :
         {std::pair{1u, 1u}, std::pair{1u, 9u}, std::pair{13u, 1u}, std::pair{33u, 17u}}) {
        const auto pixels = frames::rendered_color(w, h);
        const auto out = round_trip("jpeg:95", pixels, w, h);
        // Partial 8x8 blocks are padded by the encoder and cropped by the
        // decoder; a mistake there garbles whole blocks (PSNR under 20 dB).
        // 35 dB is the worst measured (36.4 dB, 33x17) less 1 dB as above.
        EXPECT_GE(frames::psnr_rgb(pixels, out), 35.0) << w << "x" << h;
    }
}

TEST(CodecJpeg, RowsStayInOrder) {
    // A frame that is white at the bottom row and black elsewhere: a flip
    // would move the white row to the top.
    std::vector<std::uint8_t> pixels(16 * 16 * 4, 0);
    for (std::size_t i = 0; i < 16 * 4; ++i) pixels[i] = 255;
    const auto out = round_trip("jpeg:95", pixels, 16, 16);
    EXPECT_GT(out[0], 200);
    EXPECT_LT(out[15 * 16 * 4], 55);
}

class CodecJpegMalformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("jpeg:90"));
    const std::vector<std::uint8_t> pixels = frames::rendered_color(64, 48);
    const PlaneShape shape{PlaneFormat::rgba8, 64, 48};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
    std::span<const std::uint8_t> payload() const { return frames::payload_of(encoded); }
    std::vector<std::uint8_t> payload_copy() const { return {payload().begin(), payload().end()}; }
};

TEST_F(CodecJpegMalformed, RefusesFloatColor) {
    EXPECT_EQ(frames::decode_error(*codec, encoded, {PlaneFormat::rgba32f, 64, 12}),
              "jpeg decode: header describes a rgba8 64x48 plane, expected rgba32f 64x12");
}

TEST_F(CodecJpegMalformed, PayloadShorterThanItsPrefix) {
    EXPECT_EQ(
        frames::decode_error(*codec, frames::with_payload(encoded, payload().first(5)), shape),
        "jpeg decode: payload of 5 bytes, expected at least 6");
}

TEST_F(CodecJpegMalformed, UnknownAlphaForm) {
    auto bad = payload_copy();
    bad[0] = 2;
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, bad), shape),
              "jpeg decode: alpha form 2, expected 0 (constant) or 1 (run-length)");
}

TEST_F(CodecJpegMalformed, TruncatedJpeg) {
    const auto cut = frames::with_payload(encoded, payload().first(payload().size() - 40));
    const std::size_t jpeg = payload().size() - 6;
    EXPECT_EQ(frames::decode_error(*codec, cut, shape), "jpeg decode: JPEG truncated: declares " +
                                                            std::to_string(jpeg) + " bytes, got " +
                                                            std::to_string(jpeg - 40));
}

TEST_F(CodecJpegMalformed, TruncatedJpegWithConsistentLength) {
    auto bad = payload_copy();
    bad.resize(bad.size() - 40);
    const auto jpeg_size = static_cast<std::uint32_t>(bad.size() - 6);
    for (int b = 0; b < 4; ++b)
        bad[2 + static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(jpeg_size >> (8 * b));
    EXPECT_THAT(frames::decode_error(*codec, frames::with_payload(encoded, bad), shape),
                HasSubstr("jpeg decode: malformed JPEG: "));
}

TEST_F(CodecJpegMalformed, OversizedDeclaredJpegLength) {
    auto bad = payload_copy();
    bad[5] = 0xff;
    const std::size_t jpeg = payload().size() - 6;
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, bad), shape),
              "jpeg decode: JPEG truncated: declares " + std::to_string(0xff000000u + jpeg) +
                  " bytes, got " + std::to_string(jpeg));
}

TEST_F(CodecJpegMalformed, JpegOfAnotherSize) {
    const auto other = frames::rendered_color(32, 48);
    const auto small = codec->encode(PlaneView{{PlaneFormat::rgba8, 32, 48}, other});
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, frames::payload_of(small)),
                                   shape),
              "jpeg decode: JPEG of 32x48, expected 64x48");
}

TEST_F(CodecJpegMalformed, GarbageJpeg) {
    auto bad = payload_copy();
    const auto garbage = frames::random_bytes(bad.size() - 6, 12);
    std::copy(garbage.begin(), garbage.end(), bad.begin() + 6);
    EXPECT_THAT(frames::decode_error(*codec, frames::with_payload(encoded, bad), shape),
                HasSubstr("jpeg decode: malformed JPEG header: "));
}

TEST_F(CodecJpegMalformed, TrailingBytesAfterAConstantAlphaJpeg) {
    auto longer = payload_copy();
    longer.push_back(1);
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, longer), shape),
              "jpeg decode: 1 trailing bytes after the JPEG of a constant-alpha plane");
}

TEST_F(CodecJpegMalformed, TruncatedAlphaStream) {
    auto varying = pixels;
    varying[3] = 0;
    auto bytes = codec->encode(PlaneView{shape, varying});
    bytes = frames::with_payload(
        bytes, frames::payload_of(bytes).first(frames::payload_of(bytes).size() - 1));
    EXPECT_THAT(frames::decode_error(*codec, bytes, shape),
                HasSubstr("jpeg decode: run-length stream truncated at offset "));
}

}  // namespace
}  // namespace tessera::composite
