#include "tessera/transport/frame_transfer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "frame_messages.hpp"
#include "tessera/composite/codec_header.hpp"
#include "tessera/composite/roi.hpp"
#include "transport_images.hpp"

namespace tessera::transport {
namespace {

using composite::CodecSpec;
using composite::ColorFormat;
using composite::Image;
using composite::parse_codec_spec;
using composite::PixelViewport;

const PixelViewport destination{0, 0, 160, 120};

FrameExpectations expect(ColorFormat format, bool depth) {
    return testing::expect_frame(destination, format, depth);
}

std::string refusal(const FrameMessage& message, const FrameExpectations& expected) {
    try {
        decode_frame(message, expected);
    } catch (const TransportError& e) {
        return e.what();
    }
    return "accepted";
}

using testing::expect_same;

using testing::copy_of;

struct LosslessCase {
    ColorFormat format;
    const char* color;
    const char* depth;
};

class FrameTransferLossless : public ::testing::TestWithParam<LosslessCase> {};

TEST_P(FrameTransferLossless, RoundTripIsBitExact) {
    const auto [format, color, depth] = GetParam();
    // A patch off every edge takes the cropping path, one of whole rows
    // the path that encodes and decodes in place.
    for (const PixelViewport patch : {PixelViewport{13, 7, 41, 29}, PixelViewport{0, 20, 97, 30}}) {
        const Image image = testing::patch_image({30, 40, 97, 61}, format, true, patch, 7);
        const FrameMessage message =
            encode_frame(image, parse_codec_spec(color), parse_codec_spec(depth));
        expect_same(decode_frame(message, expect(format, true)), image);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Codecs, FrameTransferLossless,
    ::testing::Values(LosslessCase{ColorFormat::rgba8, "raw", "raw"},
                      LosslessCase{ColorFormat::rgba8, "rle", "rle"},
                      LosslessCase{ColorFormat::rgba8, "lz4", "lz4"},
                      LosslessCase{ColorFormat::rgba8, "zstd:3", "zstd:3"},
                      LosslessCase{ColorFormat::rgba8, "lz4", "depth32+lz4"},
                      LosslessCase{ColorFormat::rgba16f, "rle", "depth32+zstd:1"},
                      LosslessCase{ColorFormat::rgba32f, "zstd:5", "depth32+rle"}),
    [](const auto& test) { return "case" + std::to_string(test.index); });

double psnr_rgb(const Image& a, const Image& b) {
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < a.color.size(); ++i) {
        if (i % 4 == 3) continue;
        const double d = static_cast<double>(a.color[i]) - static_cast<double>(b.color[i]);
        sum += d * d;
        ++count;
    }
    const double mse = sum / static_cast<double>(count);
    return mse == 0 ? INFINITY : 10 * std::log10(255.0 * 255.0 / mse);
}

TEST(FrameTransfer, JpegIsCloseAndKeepsAlphaAndDepthExact) {
    const Image image =
        testing::patch_image({0, 0, 160, 120}, ColorFormat::rgba8, true, {20, 10, 100, 90}, 3);
    const Image decoded = decode_frame(
        encode_frame(image, parse_codec_spec("jpeg:90"), parse_codec_spec("depth32+lz4")),
        expect(ColorFormat::rgba8, true));
    // Quality 90 without chroma subsampling on a smooth patch with 2%
    // noise stays well above 35 dB, the bound the codec's own tests use
    // for intact JPEG; a garbled block drops it under 20.
    const double psnr = psnr_rgb(image, decoded);
    RecordProperty("psnr_db", std::to_string(psnr));
    EXPECT_GE(psnr, 35.0);
    for (std::size_t i = 3; i < image.color.size(); i += 4) {
        ASSERT_EQ(decoded.color[i], image.color[i]) << "alpha of pixel " << i / 4;
    }
    EXPECT_TRUE(testing::same_depth_bits(decoded, image));
    EXPECT_EQ(decoded.roi, image.roi);
}

TEST(FrameTransfer, QuantizedDepthIsWithinHalfAStep) {
    const Image image =
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, {5, 5, 40, 30}, 4, 0);
    for (const int bits : {16, 24}) {
        const CodecSpec spec = parse_codec_spec("depth" + std::to_string(bits) + "+lz4");
        const Image decoded = decode_frame(encode_frame(image, parse_codec_spec("lz4"), spec),
                                           expect(ColorFormat::rgba8, true));
        // The depth codec's bound: half a step of 2^bits - 1 levels, plus
        // float32 rounding of the step.
        const double tolerance = 0.5 / (std::ldexp(1.0, bits) - 1) + 1e-7;
        for (std::size_t i = 0; i < image.depth.size(); ++i) {
            ASSERT_NEAR(decoded.depth[i], image.depth[i], tolerance)
                << bits << " bits, pixel " << i;
        }
        EXPECT_EQ(decoded.color, image.color);
    }
}

TEST(FrameTransfer, EmptyRegionOfInterestSendsNoPixels) {
    composite::ClearValue clear{{0.25f, 0.5f, 0.75f, 1.f}, 0.5f};
    const Image image = composite::make_image({8, 9, 50, 40}, ColorFormat::rgba8, true, clear);
    const FrameMessage message =
        encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"));
    EXPECT_TRUE(message.payloads.empty());
    EXPECT_FALSE(message.header.has_color_plane());
    EXPECT_FALSE(message.header.has_depth_plane());
    const Image decoded = decode_frame(message, expect(ColorFormat::rgba8, true));
    expect_same(decoded, image);
}

TEST(FrameTransfer, PartialRegionOfInterestSendsOnlyIt) {
    const PixelViewport patch{10, 12, 21, 17};
    const Image image = testing::patch_image({0, 0, 100, 80}, ColorFormat::rgba8, true, patch, 5);
    ASSERT_EQ(image.roi, patch);
    const FrameMessage message =
        encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"));
    const std::size_t pixels = 21 * 17;
    EXPECT_EQ(message.header.color_plane().raw_size(), pixels * 4);
    EXPECT_EQ(message.header.depth_plane().raw_size(), pixels * 4);
    ASSERT_EQ(message.payloads.size(), 2u);
    // Raw is the region's pixels alone, without a codec header.
    EXPECT_EQ(message.payloads[0].size(), pixels * 4);
    EXPECT_EQ(message.payloads[1].size(), pixels * 4);
    EXPECT_EQ(message.header.color_plane().encoded_size(), pixels * 4);
    expect_same(decode_frame(message, expect(ColorFormat::rgba8, true)), image);
}

TEST(FrameTransfer, SharedImageIsSentFromItsOwnMemory) {
    // Whole rows of the image: the raw planes are the image's buffers.
    const PixelViewport rows{0, 10, 64, 20};
    auto image = std::make_shared<const Image>(
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, rows, 12));
    ASSERT_EQ(image->roi, rows);
    const std::weak_ptr<const Image> watch = image;
    const Image expected = *image;
    FrameMessage message =
        encode_frame(std::move(image), parse_codec_spec("raw"), parse_codec_spec("raw"));
    ASSERT_EQ(message.payloads.size(), 2u);
    const auto held = watch.lock();
    ASSERT_TRUE(held);
    EXPECT_EQ(message.payloads[0].data(),
              static_cast<const void*>(held->color.data() + 10 * 64 * 4));
    EXPECT_EQ(message.payloads[1].data(), static_cast<const void*>(held->depth.data() + 10 * 64));
    expect_same(decode_frame(message, expect(ColorFormat::rgba8, true)), expected);
    // Each payload holds the image; it goes with the last of them.
    EXPECT_EQ(watch.use_count(), 3);
    message.payloads.clear();
    EXPECT_EQ(watch.use_count(), 1);  // `held` alone
}

TEST(FrameTransfer, SharedImageOfACroppedRegionOrAnotherCodecIsEncodedAsBefore) {
    auto image = std::make_shared<const Image>(
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, {5, 6, 30, 20}, 13));
    for (const char* codec : {"raw", "lz4"}) {
        const FrameMessage shared =
            encode_frame(image, parse_codec_spec(codec), parse_codec_spec("depth32+lz4"));
        const FrameMessage plain =
            encode_frame(*image, parse_codec_spec(codec), parse_codec_spec("depth32+lz4"));
        ASSERT_EQ(shared.payloads.size(), plain.payloads.size());
        for (std::size_t i = 0; i < shared.payloads.size(); ++i) {
            EXPECT_NE(shared.payloads[i].data(), static_cast<const void*>(image->color.data()));
            EXPECT_EQ(shared.payloads[i], plain.payloads[i]) << codec << " payload " << i;
        }
        expect_same(decode_frame(shared, expect(ColorFormat::rgba8, true)), *image);
    }
    EXPECT_EQ(image.use_count(), 1);
}

TEST(FrameTransfer, DecodeIntoAnImageReusesItsBuffersAndClearsOutsideTheRegion) {
    const Image first =
        testing::patch_image({0, 0, 50, 40}, ColorFormat::rgba8, true, {0, 0, 50, 40}, 14);
    composite::ClearValue clear{{0.25f, 0.5f, 0.75f, 1.f}, 0.5f};
    Image second = composite::make_image({0, 0, 50, 40}, ColorFormat::rgba8, true, clear);
    const Image patch =
        testing::patch_image({0, 0, 50, 40}, ColorFormat::rgba8, true, {7, 9, 20, 11}, 15);
    for (int y = 9; y < 20; ++y) {
        for (int x = 7; x < 27; ++x) {
            const std::size_t i = std::size_t(y) * 50 + std::size_t(x);
            std::copy_n(&patch.color[i * 4], 4, &second.color[i * 4]);
            second.depth[i] = patch.depth[i];
        }
    }
    composite::update_roi(second);
    ASSERT_EQ(second.roi, (PixelViewport{7, 9, 20, 11}));
    for (const char* codec : {"raw", "lz4"}) {
        Image reused;
        decode_frame(encode_frame(first, parse_codec_spec(codec), parse_codec_spec(codec)),
                     expect(ColorFormat::rgba8, true), reused);
        expect_same(reused, first);
        const auto* color = reused.color.data();
        const auto* depth = reused.depth.data();
        // Every pixel of the first frame differs from the second's clear
        // value, so a pixel left over outside the region would show.
        decode_frame(encode_frame(second, parse_codec_spec(codec), parse_codec_spec(codec)),
                     expect(ColorFormat::rgba8, true), reused);
        expect_same(reused, second);
        EXPECT_EQ(reused.color.data(), color) << codec;
        EXPECT_EQ(reused.depth.data(), depth) << codec;
    }
}

TEST(FrameTransfer, ARawFrameOfEveryPixelIsDecodedWhereItArrived) {
    const Image image =
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, {0, 0, 64, 48}, 16);
    auto message = std::make_shared<const FrameMessage>(
        encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw")));
    const std::weak_ptr<const FrameMessage> watch = message;
    Image decoded;
    decode_frame(message, expect(ColorFormat::rgba8, true), decoded);
    expect_same(decoded, image);
    ASSERT_TRUE(decoded.color.borrowed());
    ASSERT_TRUE(decoded.depth.borrowed());
    EXPECT_EQ(std::as_const(decoded).color.data(), message->payloads[0].data());
    EXPECT_EQ(static_cast<const void*>(std::as_const(decoded).depth.data()),
              message->payloads[1].data());

    {
        // A write goes to the image's own copy, never into the message.
        Image written = decoded;
        written.color[0] ^= 0xFFu;
        EXPECT_FALSE(written.color.borrowed());
        EXPECT_TRUE(written.depth.borrowed());
        EXPECT_EQ(std::as_const(decoded).color[0], image.color[0]);
    }

    // The image and its copies keep the message; the last of them lets go.
    message.reset();
    EXPECT_FALSE(watch.expired());
    Image copied = decoded;
    decoded = Image{};
    EXPECT_FALSE(watch.expired());
    expect_same(copied, image);
    copied = Image{};
    EXPECT_TRUE(watch.expired());
}

TEST(FrameTransfer, APlaneOfPartOfTheFrameAnEncodedOneOrAMisalignedOneIsCopied) {
    const Image whole =
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, {0, 0, 64, 48}, 17);
    const Image part =
        testing::patch_image({0, 0, 64, 48}, ColorFormat::rgba8, true, {0, 4, 64, 20}, 18);
    // The depth payload one byte into its memory: floats there are misaligned.
    const FrameMessage raw = encode_frame(whole, parse_codec_spec("raw"), parse_codec_spec("raw"));
    std::vector<std::uint8_t> unaligned(raw.payloads[1].size() + 1);
    std::memcpy(unaligned.data() + 1, raw.payloads[1].data(), raw.payloads[1].size());
    FrameMessage misaligned = copy_of(raw);
    misaligned.payloads[1] = zmq::message_t(unaligned.data() + 1, raw.payloads[1].size(), nullptr);

    struct Case {
        const char* what;
        std::shared_ptr<const FrameMessage> message;
        const Image* image;
        bool color_lent;
    };
    const std::vector<Case> cases{
        {"part of the frame",
         std::make_shared<const FrameMessage>(
             encode_frame(part, parse_codec_spec("raw"), parse_codec_spec("raw"))),
         &part, false},
        {"lz4",
         std::make_shared<const FrameMessage>(
             encode_frame(whole, parse_codec_spec("lz4"), parse_codec_spec("depth32+lz4"))),
         &whole, false},
        {"misaligned depth", std::make_shared<const FrameMessage>(std::move(misaligned)), &whole,
         true},
    };
    for (const Case& c : cases) {
        // An image that borrowed the last frame lets that frame go.
        auto last = std::make_shared<const FrameMessage>(copy_of(raw));
        const std::weak_ptr<const FrameMessage> watch = last;
        Image decoded;
        decode_frame(std::move(last), expect(ColorFormat::rgba8, true), decoded);
        ASSERT_TRUE(decoded.depth.borrowed());
        decode_frame(c.message, expect(ColorFormat::rgba8, true), decoded);
        expect_same(decoded, *c.image);
        EXPECT_EQ(decoded.color.borrowed(), c.color_lent) << c.what;
        EXPECT_FALSE(decoded.depth.borrowed()) << c.what;
        EXPECT_TRUE(watch.expired()) << c.what;
    }
}

TEST(FrameTransfer, ImageWithoutDepthOrColor) {
    const Image color_only =
        testing::patch_image({0, 0, 30, 20}, ColorFormat::rgba16f, false, {1, 2, 3, 4}, 6);
    const FrameMessage message =
        encode_frame(color_only, parse_codec_spec("lz4"), parse_codec_spec("lz4"));
    EXPECT_EQ(message.payloads.size(), 1u);
    expect_same(decode_frame(message, expect(ColorFormat::rgba16f, false)), color_only);

    Image depth_only = composite::make_image({0, 0, 30, 20}, ColorFormat::none, true);
    depth_only.depth[45] = 0.25f;
    composite::update_roi(depth_only);
    const FrameMessage depth_message =
        encode_frame(depth_only, parse_codec_spec("lz4"), parse_codec_spec("depth32+zstd:3"));
    EXPECT_EQ(depth_message.payloads.size(), 1u);
    expect_same(decode_frame(depth_message, expect(ColorFormat::none, true)), depth_only);
}

TEST(FrameTransfer, LabelTravelsAndIsChecked) {
    const Image image =
        testing::patch_image({0, 0, 16, 16}, ColorFormat::rgba8, false, {0, 0, 4, 4}, 8);
    const FrameMessage message =
        encode_frame(image, parse_codec_spec("lz4"), parse_codec_spec("lz4"),
                     {.session_id = "s1",
                      .frame_number = 42,
                      .output_frame = "frame.tile1",
                      .channel = "channel2",
                      .eye = "cyclop"});
    EXPECT_EQ(message.header.channel(), "channel2");
    EXPECT_EQ(message.header.eye(), "cyclop");
    FrameExpectations expected = expect(ColorFormat::rgba8, false);
    expected.session_id = "s1";
    expected.frame_number = 42;
    expected.output_frame = "frame.tile1";
    EXPECT_EQ(refusal(message, expected), "accepted");
    expected.frame_number = 41;
    EXPECT_EQ(refusal(message, expected), "decode_frame: frame 42, expected 41");
    expected.frame_number = 42;
    expected.session_id = "s2";
    EXPECT_EQ(refusal(message, expected), "decode_frame: session 's1', expected 's2'");
    expected.session_id = "s1";
    expected.output_frame = "frame.tile2";
    EXPECT_EQ(refusal(message, expected),
              "decode_frame: output frame 'frame.tile1', expected 'frame.tile2'");
}

TEST(FrameTransfer, EncodeRefusesACodecThatDoesNotTakeTheBuffer) {
    const Image image =
        testing::patch_image({0, 0, 16, 16}, ColorFormat::rgba32f, false, {0, 0, 4, 4}, 9);
    EXPECT_THROW(encode_frame(image, parse_codec_spec("jpeg:90"), parse_codec_spec("lz4")),
                 composite::CodecError);
    Image broken = image;
    broken.color.pop_back();
    EXPECT_THROW(encode_frame(broken, parse_codec_spec("lz4"), parse_codec_spec("lz4")),
                 std::invalid_argument);
}

class FrameTransferRefuses : public ::testing::Test {
protected:
    const Image image =
        testing::patch_image({30, 40, 97, 61}, ColorFormat::rgba8, true, {13, 7, 41, 29}, 11);
    const FrameMessage message =
        encode_frame(image, parse_codec_spec("lz4"), parse_codec_spec("depth32+lz4"));
    const FrameExpectations expected = expect(ColorFormat::rgba8, true);
};

TEST_F(FrameTransferRefuses, ViewportOutsideTheDestination) {
    FrameMessage m = copy_of(message);
    m.header.mutable_viewport()->set_x(100);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: viewport [100 40 97 61], expected one inside the destination "
              "[0 0 160 120]");
    m.header.mutable_viewport()->set_x(30);
    m.header.mutable_viewport()->set_w(-1);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: viewport [30 40 -1 61], expected one inside the destination "
              "[0 0 160 120]");
    m.header.mutable_viewport()->set_w(2147483647);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: viewport [30 40 2147483647 61], expected one inside the destination "
              "[0 0 160 120]");
}

TEST_F(FrameTransferRefuses, UnexpectedColorFormat) {
    EXPECT_EQ(refusal(message, expect(ColorFormat::rgba16f, true)),
              "decode_frame: color format rgba8, expected rgba16f");
    FrameMessage m = copy_of(message);
    m.header.set_color_format(static_cast<v1::ColorFormat>(9));
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color format 9, expected none, rgba8, rgba16f or rgba32f");
}

TEST_F(FrameTransferRefuses, MissingDepth) {
    EXPECT_EQ(refusal(message, expect(ColorFormat::rgba8, false)),
              "decode_frame: depth in a frame of [30 40 97 61], expected none");
}

TEST_F(FrameTransferRefuses, RegionOfInterestLeavingTheFrame) {
    FrameMessage m = copy_of(message);
    m.header.mutable_roi()->set_w(90);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: region of interest [13 7 90 29] leaves the frame of size 97x61");
}

TEST_F(FrameTransferRefuses, MissingPlane) {
    FrameMessage m = copy_of(message);
    m.header.clear_depth_plane();
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: planes color, expected color depth for region of interest "
              "[13 7 41 29]");
}

TEST_F(FrameTransferRefuses, PlanesForAnEmptyRegionOfInterest) {
    FrameMessage m = copy_of(message);
    m.header.mutable_roi()->set_w(0);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: planes color depth, expected none for region of interest "
              "[13 7 0 29]");
}

TEST_F(FrameTransferRefuses, WrongPayloadCount) {
    FrameMessage m = copy_of(message);
    m.payloads.pop_back();
    EXPECT_EQ(refusal(m, expected), "decode_frame: 1 payloads, expected 2, one per plane");
}

TEST_F(FrameTransferRefuses, RawSizeThatIsNotTheRegionOfInterest) {
    FrameMessage m = copy_of(message);
    m.header.mutable_color_plane()->set_raw_size(4);
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color plane of 4 raw bytes, expected 4756 for rgba8 region of "
              "interest [13 7 41 29]");
}

TEST_F(FrameTransferRefuses, TruncatedPlane) {
    FrameMessage m = copy_of(message);
    const auto bytes = payload_bytes(m.payloads[1]);
    m.payloads[1] = make_payload({bytes.begin(), bytes.end() - 10});
    EXPECT_EQ(refusal(m, expected), "decode_frame: depth plane of " +
                                        std::to_string(message.payloads[1].size()) +
                                        " encoded bytes, its payload holds " +
                                        std::to_string(message.payloads[1].size() - 10));
}

TEST_F(FrameTransferRefuses, RawPayloadThatIsNotThePixelsAlone) {
    FrameMessage m = encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"));
    // A raw plane with a codec header in front, as an older sender made it.
    const auto bytes = payload_bytes(m.payloads[0]);
    std::vector<std::uint8_t> longer(composite::encoded_header_size, 0);
    longer.insert(longer.end(), bytes.begin(), bytes.end());
    m.header.mutable_color_plane()->set_encoded_size(longer.size());
    m.payloads[0] = make_payload(std::move(longer));
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color plane: raw payload of " +
                  std::to_string(41 * 29 * 4 + composite::encoded_header_size) +
                  " bytes, expected 4756, the pixels alone");
}

TEST_F(FrameTransferRefuses, UnknownCodec) {
    FrameMessage m = copy_of(message);
    m.header.mutable_color_plane()->set_codec("lz5");
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color plane: codec spec parse: \"lz5\": unknown codec \"lz5\", "
              "expected raw, rle, lz4, zstd:L, jpeg:Q or depthB+codec");
}

TEST_F(FrameTransferRefuses, CodecDataOfAnotherCodec) {
    FrameMessage m = copy_of(message);
    m.header.mutable_color_plane()->set_codec("zstd:3");
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color plane: zstd decode: header names codec lz4, expected zstd");
}

TEST_F(FrameTransferRefuses, CorruptCodecData) {
    FrameMessage m = copy_of(message);
    auto* data = static_cast<std::uint8_t*>(m.payloads[0].data());
    // Past the codec header: the LZ4 block itself.
    for (std::size_t i = composite::encoded_header_size; i < m.payloads[0].size(); ++i) {
        data[i] = 0xff;
    }
    EXPECT_EQ(refusal(m, expected),
              "decode_frame: color plane: lz4 decode: malformed lz4 block of " +
                  std::to_string(m.payloads[0].size() - composite::encoded_header_size) + " bytes");
}

}  // namespace
}  // namespace tessera::transport
