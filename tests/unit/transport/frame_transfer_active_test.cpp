// frame_transfer's Layout::active: frames that send their active pixels
// alone, with their runs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tessera/composite/roi.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "frame_messages.hpp"
#include "transport_images.hpp"

namespace tessera::transport {
namespace {

using composite::ColorFormat;
using composite::Image;
using composite::parse_codec_spec;
using composite::PixelViewport;
using ::testing::HasSubstr;

const PixelViewport destination{0, 0, 160, 120};

FrameExpectations expect(ColorFormat format, bool depth) {
    return testing::expect_frame(destination, format, depth);
}

// A shaded disc on the clear value: about pi/4 of its bounding box is
// active, under active_worth's share, in runs of 69 pixels on average,
// over its 64.
Image disc_image(ColorFormat format, bool depth, std::uint32_t seed) {
    const PixelViewport viewport{10, 20, 120, 90};
    Image image = testing::patch_image(viewport, format, depth, {0, 0, 120, 90}, seed);
    const Image clear = composite::make_image(viewport, format, depth);
    const std::size_t bpp = composite::bytes_per_pixel(format);
    for (int y = 0; y < viewport.h; ++y) {
        for (int x = 0; x < viewport.w; ++x) {
            const double dx = x + .5 - 60;
            const double dy = y + .5 - 45;
            if (dx * dx + dy * dy < 44 * 44) continue;
            const auto p = static_cast<std::size_t>(y * viewport.w + x);
            std::memcpy(image.color.data() + p * bpp, clear.color.data() + p * bpp, bpp);
            if (depth) image.depth[p] = clear.depth[p];
        }
    }
    composite::update_roi(image);
    return image;
}

using testing::expect_same;

std::size_t bytes_of(const FrameMessage& message) {
    std::size_t bytes = 0;
    for (const auto& part : message.payloads) bytes += part.size();
    return bytes;
}

TEST(FrameTransferActive, ADiscTravelsAsItsActivePixelsAndArrivesBitExact) {
    struct Case {
        ColorFormat format;
        const char* color;
        const char* depth;
    };
    for (const Case c :
         {Case{ColorFormat::rgba8, "raw", "raw"}, Case{ColorFormat::rgba8, "lz4", "depth32+lz4"},
          Case{ColorFormat::rgba16f, "rle", "depth32+zstd:1"},
          Case{ColorFormat::rgba32f, "zstd:1", "depth32+rle"}}) {
        SCOPED_TRACE(std::string(composite::to_string(c.format)) + " " + c.color + "/" + c.depth);
        const Image image = disc_image(c.format, true, 3);
        const auto color = parse_codec_spec(c.color);
        const auto depth = parse_codec_spec(c.depth);
        const auto active = std::make_shared<const FrameMessage>(
            encode_frame(image, color, depth, {}, Layout::active));
        const FrameMessage rows = encode_frame(image, color, depth, {}, Layout::roi);
        ASSERT_TRUE(carries_active_pixels(*active));
        EXPECT_FALSE(carries_active_pixels(rows));
        // Runs, color, depth.
        EXPECT_EQ(active->payloads.size(), 3u);
        if (color.kind == composite::CodecKind::raw) {
            // The corners of the bounding box stay behind: about 1 - pi/4.
            EXPECT_LT(bytes_of(*active), bytes_of(rows) * 85 / 100);
        }
        expect_same(decode_frame(*active, expect(c.format, true)), image);
        const composite::SparseImage sparse = decode_sparse_frame(active, expect(c.format, true));
        expect_same(composite::to_dense(sparse), image);
    }
}

TEST(FrameTransferActive, RawActivePixelsAreReadWhereTheyArrived) {
    const Image image = disc_image(ColorFormat::rgba8, true, 4);
    auto message = std::make_shared<const FrameMessage>(
        encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"), {}, Layout::active));
    const std::weak_ptr<const FrameMessage> watch = message;
    composite::SparseImage sparse = decode_sparse_frame(message, expect(ColorFormat::rgba8, true));
    ASSERT_TRUE(sparse.color.borrowed());
    ASSERT_TRUE(sparse.depth_values.borrowed());
    EXPECT_EQ(std::as_const(sparse).color.data(), message->payloads[1].data());
    EXPECT_EQ(static_cast<const void*>(std::as_const(sparse).depth_values.data()),
              message->payloads[2].data());
    message.reset();
    EXPECT_FALSE(watch.expired());
    sparse = composite::SparseImage{};
    EXPECT_TRUE(watch.expired());
}

TEST(FrameTransferActive, MostlyActiveFramesAndJpegColorTravelAsRows) {
    const Image patch =
        testing::patch_image(destination, ColorFormat::rgba8, true, {5, 5, 100, 80}, 5);
    EXPECT_FALSE(carries_active_pixels(
        encode_frame(patch, parse_codec_spec("raw"), parse_codec_spec("raw"), {}, Layout::active)));
    const Image disc = disc_image(ColorFormat::rgba8, true, 6);
    const FrameMessage jpeg = encode_frame(disc, parse_codec_spec("jpeg:90"),
                                           parse_codec_spec("raw"), {}, Layout::active);
    EXPECT_FALSE(carries_active_pixels(jpeg));
    EXPECT_EQ(decode_frame(jpeg, expect(ColorFormat::rgba8, true)).depth, disc.depth);
}

TEST(FrameTransferActive, ARegionOfInterestWithNothingActiveInItTravelsEmpty) {
    Image image = composite::make_image({0, 0, 64, 64}, ColorFormat::rgba8, true);
    // A bound a kernel kept, over pixels that are all clear again.
    image.roi = {8, 8, 40, 40};
    const FrameMessage message =
        encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"), {}, Layout::active);
    EXPECT_TRUE(message.payloads.empty());
    const Image decoded = decode_frame(message, expect(ColorFormat::rgba8, true));
    EXPECT_TRUE(decoded.roi.empty());
    EXPECT_EQ(decoded.color, image.color);
    EXPECT_EQ(decoded.depth, image.depth);
}

TEST(FrameTransferActive, ActivePixelsGoThroughSharedMemoryWithTheirRuns) {
    const std::string root = ::testing::TempDir() + "/frame-transfer-active-XXXXXX";
    std::string folder = root;
    ASSERT_NE(::mkdtemp(folder.data()), nullptr);
    {
        SharedMemoryPool sender("test", {.min_plane_bytes = 1}, folder);
        SharedMemoryReader reader;
        const Image image = disc_image(ColorFormat::rgba8, true, 7);
        FrameMessage message =
            sender.place(encode_frame(image, parse_codec_spec("raw"), parse_codec_spec("raw"), {},
                                      Layout::active),
                         1);
        EXPECT_TRUE(message.header.runs_plane().has_shared());
        EXPECT_TRUE(names_shared_memory(message));
        reader.resolve(message);
        EXPECT_FALSE(names_shared_memory(message));
        expect_same(decode_frame(message, expect(ColorFormat::rgba8, true)), image);
    }
    std::filesystem::remove_all(folder);
}

// --- refusals ----------------------------------------------------------------

class FrameTransferActiveRefuses : public ::testing::Test {
protected:
    FrameMessage good() const {
        return encode_frame(disc_image(ColorFormat::rgba8, true, 8), parse_codec_spec("raw"),
                            parse_codec_spec("raw"), {}, Layout::active);
    }
    static std::string refusal(FrameMessage message) {
        try {
            decode_frame(message, expect(ColorFormat::rgba8, true));
        } catch (const TransportError& e) {
            return e.what();
        }
        return "accepted";
    }
    static std::vector<std::uint32_t> runs_of(const FrameMessage& message) {
        std::vector<std::uint32_t> runs(message.payloads[0].size() / 4);
        std::memcpy(runs.data(), message.payloads[0].data(), message.payloads[0].size());
        return runs;
    }
    static void set_runs(FrameMessage& message, const std::vector<std::uint32_t>& runs) {
        std::vector<std::uint8_t> bytes(runs.size() * 4);
        std::memcpy(bytes.data(), runs.data(), bytes.size());
        message.payloads[0] = make_payload(std::move(bytes));
        message.header.mutable_runs_plane()->set_raw_size(runs.size() * 4);
        message.header.mutable_runs_plane()->set_encoded_size(runs.size() * 4);
    }
};

TEST_F(FrameTransferActiveRefuses, RunsThatDoNotCoverTheRegionOfInterest) {
    FrameMessage message = good();
    auto runs = runs_of(message);
    runs[0] += 1;
    set_runs(message, runs);
    EXPECT_THAT(refusal(std::move(message)), HasSubstr("runs cover"));
}

TEST_F(FrameTransferActiveRefuses, RunsThatAreNotPairs) {
    FrameMessage message = good();
    auto runs = runs_of(message);
    runs.push_back(0);
    set_runs(message, runs);
    EXPECT_THAT(refusal(std::move(message)), HasSubstr("expected pairs of uint32"));
}

TEST_F(FrameTransferActiveRefuses, RunsOfAnotherCodecOrSize) {
    FrameMessage lz4 = good();
    lz4.header.mutable_runs_plane()->set_codec("lz4");
    EXPECT_THAT(refusal(std::move(lz4)), HasSubstr("runs plane of codec lz4, expected raw"));
    FrameMessage sized = good();
    sized.header.mutable_runs_plane()->set_encoded_size(3);
    EXPECT_THAT(refusal(std::move(sized)), HasSubstr("runs plane of"));
}

TEST_F(FrameTransferActiveRefuses, RunsOfMoreActivePixelsThanThePlanesHold) {
    FrameMessage message = good();
    auto runs = runs_of(message);
    // One inactive pixel turned active: the runs still cover the region.
    ASSERT_GT(runs[2], 0u);
    runs[1] += 1;
    runs[2] -= 1;
    set_runs(message, runs);
    EXPECT_THAT(refusal(std::move(message)), HasSubstr("raw bytes, expected"));
}

TEST_F(FrameTransferActiveRefuses, RunsForAnEmptyRegionOfInterest) {
    FrameMessage message = good();
    message.header.mutable_roi()->set_w(0);
    EXPECT_THAT(refusal(std::move(message)), HasSubstr("planes"));
}

TEST_F(FrameTransferActiveRefuses, AFrameOfEveryPixelWhereActivePixelsAreAsked) {
    const FrameMessage rows = encode_frame(disc_image(ColorFormat::rgba8, true, 9),
                                           parse_codec_spec("raw"), parse_codec_spec("raw"));
    try {
        decode_sparse_frame(std::make_shared<const FrameMessage>(testing::copy_of(rows)),
                            expect(ColorFormat::rgba8, true));
        FAIL() << "accepted";
    } catch (const TransportError& e) {
        EXPECT_THAT(e.what(), HasSubstr("expected runs"));
    }
}

}  // namespace
}  // namespace tessera::transport
