#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "codec_frames.hpp"

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::vector<float> round_trip(const char* spec, const std::vector<float>& depth, std::uint32_t w,
                              std::uint32_t h) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneShape shape{PlaneFormat::depth32f, w, h};
    const auto bytes = frames::depth_bytes(depth);
    return frames::depth_values(codec->decode(codec->encode(PlaneView{shape, bytes}), shape));
}

// Every depth step of a 16-bit quantizer, its midpoints, and the ends, so
// the worst case of rounding is in the test, plus a rendered frame.
std::vector<float> hard_depths() {
    std::vector<float> out;
    for (int i = 0; i <= 65535; ++i) out.push_back(static_cast<float>(i / 65535.0));
    for (int i = 0; i < 65535; ++i) out.push_back(static_cast<float>((i + 0.5) / 65535.0));
    out.push_back(std::nextafter(1.0f, 0.0f));
    out.push_back(0.0f);
    out.push_back(1.0f);
    while (out.size() % 512 != 0) out.push_back(0.5f);
    return out;
}

struct BitsBound {
    const char* spec;
    double max_error;
};

class CodecDepthQuantized : public ::testing::TestWithParam<BitsBound> {};

TEST_P(CodecDepthQuantized, MaxErrorWithinOneStepOfTheRange) {
    const auto depth = hard_depths();
    const auto h = static_cast<std::uint32_t>(depth.size() / 512);
    EXPECT_LE(frames::max_depth_error(depth, round_trip(GetParam().spec, depth, 512, h)),
              GetParam().max_error);
    const auto rendered = frames::rendered_depth(321, 203);
    EXPECT_LE(frames::max_depth_error(rendered, round_trip(GetParam().spec, rendered, 321, 203)),
              GetParam().max_error);
}

// The bounds the codec states: 1 / (2^bits - 1) of the range [0, 1]. Half
// a step is the rounding; float32 rounding of the decoded value adds at
// most 2^-25, which for 24 bits still fits inside one step.
INSTANTIATE_TEST_SUITE_P(Bits, CodecDepthQuantized,
                         ::testing::Values(BitsBound{"depth16+lz4", 1.0 / 65535.0},
                                           BitsBound{"depth16+rle", 1.0 / 65535.0},
                                           BitsBound{"depth24+zstd:3", 1.0 / 16777215.0},
                                           BitsBound{"depth24+raw", 1.0 / 16777215.0}),
                         [](const auto& param_info) {
                             std::string name = param_info.param.spec;
                             for (char& c : name)
                                 c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                             return name;
                         });

TEST(CodecDepth, SixteenBitsHitsHalfAStepAtWorst) {
    const auto depth = hard_depths();
    const auto h = static_cast<std::uint32_t>(depth.size() / 512);
    const double error = frames::max_depth_error(depth, round_trip("depth16+lz4", depth, 512, h));
    // The midpoints are the worst case: half a step, give or take float32.
    EXPECT_NEAR(error, 0.5 / 65535.0, 1e-7);
}

TEST(CodecDepth, EndsOfTheRangeAreExact) {
    const std::vector<float> ends = {0.0f, 1.0f, 1.0f, 0.0f};
    for (const char* spec : {"depth16+lz4", "depth24+lz4"}) {
        EXPECT_EQ(round_trip(spec, ends, 2, 2), ends) << spec;
    }
}

TEST(CodecDepth, Float32IsBitExactIncludingNanAndInfinity) {
    auto depth = frames::rendered_depth(33, 17);
    depth[0] = std::numeric_limits<float>::quiet_NaN();
    depth[1] = std::numeric_limits<float>::infinity();
    depth[2] = -std::numeric_limits<float>::infinity();
    depth[3] = -0.0f;
    const auto bytes = frames::depth_bytes(depth);
    for (const char* spec : {"depth32+raw", "depth32+rle", "depth32+lz4", "depth32+zstd:5"}) {
        EXPECT_EQ(frames::depth_bytes(round_trip(spec, depth, 33, 17)), bytes) << spec;
    }
}

TEST(CodecDepth, QuantizingRefusesDepthOutsideTheRange) {
    const auto codec = make_codec(parse_codec_spec("depth16+lz4"));
    for (const auto& [value, text] :
         {std::pair{std::numeric_limits<float>::quiet_NaN(), "nan"}, std::pair{1.5f, "1.500000"},
          std::pair{-std::numeric_limits<float>::infinity(), "-inf"}}) {
        std::vector<float> depth(12, 0.5f);
        depth[7] = value;
        const auto bytes = frames::depth_bytes(depth);
        try {
            codec->encode(PlaneView{{PlaneFormat::depth32f, 4, 3}, bytes});
            FAIL() << "expected CodecError for " << text;
        } catch (const CodecError& e) {
            EXPECT_EQ(std::string(e.what()),
                      std::string("depth16+lz4 encode: depth ") + text +
                          " at pixel (3, 1), expected window depth in [0, 1]; depth32 carries "
                          "any float");
        }
    }
}

TEST(CodecDepth, QuantizedDepthIsSmaller) {
    const auto depth = frames::rendered_depth(320, 256);
    const auto bytes = frames::depth_bytes(depth);
    const PlaneView plane{{PlaneFormat::depth32f, 320, 256}, bytes};
    const auto size = [&](const char* spec) {
        return make_codec(parse_codec_spec(spec))->encode(plane).size();
    };
    EXPECT_LT(size("depth16+zstd:3"), size("depth24+zstd:3"));
    EXPECT_LT(size("depth24+zstd:3"), size("depth32+zstd:3"));
}

TEST(CodecDepth, AnyDepthCodecDecodesByTheHeader) {
    const auto depth = frames::rendered_depth(40, 30);
    const auto bytes = frames::depth_bytes(depth);
    const PlaneShape shape{PlaneFormat::depth32f, 40, 30};
    const auto encoded = make_codec(parse_codec_spec("depth16+zstd:9"))->encode({shape, bytes});
    const auto other = make_codec(parse_codec_spec("depth24+rle"));
    EXPECT_LE(frames::max_depth_error(depth, frames::depth_values(other->decode(encoded, shape))),
              1.0 / 65535.0);
}

class CodecDepthMalformed : public ::testing::Test {
protected:
    const std::unique_ptr<Codec> codec = make_codec(parse_codec_spec("depth16+lz4"));
    const std::vector<std::uint8_t> pixels = frames::depth_bytes(frames::rendered_depth(16, 8));
    const PlaneShape shape{PlaneFormat::depth32f, 16, 8};
    const std::vector<std::uint8_t> encoded = codec->encode(PlaneView{shape, pixels});
    std::span<const std::uint8_t> payload() const { return frames::payload_of(encoded); }
};

TEST_F(CodecDepthMalformed, UnknownBitDepth) {
    auto bytes = encoded;
    bytes[7] = 8;
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "depth decode: header states 8 bits, expected 16, 24 or 32");
}

TEST_F(CodecDepthMalformed, TruncatedInnerEncoding) {
    const auto cut = frames::with_payload(encoded, payload().first(payload().size() - 1));
    EXPECT_THAT(frames::decode_error(*codec, cut, shape),
                HasSubstr("depth decode: inner encoding: header read: truncated: header declares"));
}

TEST_F(CodecDepthMalformed, InnerEncodingOfTheWrongFormat) {
    auto bytes = encoded;
    bytes[7] = 24;  // the inner plane is depth16, the header now says 24 bits
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "depth decode: inner encoding: lz4 decode: header describes a depth16 16x8 plane, "
              "expected depth24 16x8");
}

TEST_F(CodecDepthMalformed, InnerCodecThatIsNotLossless) {
    auto bytes = encoded;
    bytes[encoded_header_size + 5] = static_cast<std::uint8_t>(CodecKind::jpeg);
    EXPECT_EQ(frames::decode_error(*codec, bytes, shape),
              "depth decode: inner codec jpeg, expected raw, rle, lz4 or zstd");
}

TEST_F(CodecDepthMalformed, OversizedDeclaredLength) {
    auto bytes = encoded;
    bytes[encoded_header_size + 18] = 0x40;  // the inner header's payload size
    EXPECT_THAT(
        frames::decode_error(*codec, bytes, shape),
        HasSubstr("depth decode: inner encoding: header read: truncated: header declares 4194"));
}

TEST_F(CodecDepthMalformed, Garbage) {
    const auto garbage = frames::random_bytes(payload().size(), 21);
    EXPECT_EQ(frames::decode_error(*codec, frames::with_payload(encoded, garbage), shape),
              "depth decode: inner encoding: header read: bad magic: expected \"TSPL\"");
}

}  // namespace
}  // namespace tessera::composite
