#include "tessera/composite/binary_swap.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "schedule_harness.hpp"
#include "tessera/composite/roi.hpp"

namespace tessera::composite {
namespace {

const testing::ScheduleFunction schedule = [](Communicator& c, const Image& local, CompositeOp op,
                                              Image& result, int threads) {
    binary_swap(c, local, op, result, threads);
};

class BinarySwapOddProcessCounts : public ::testing::TestWithParam<int> {};

TEST_P(BinarySwapOddProcessCounts, DepthEqualsTheSequentialCompositeBitForBit) {
    const auto images = testing::depth_images(GetParam(), {0, 0, 97, 61});
    const Image expected = composite_images(images, CompositeOp::depth);
    const Image result = testing::run_schedule(schedule, images, CompositeOp::depth);
    EXPECT_EQ(result.viewport, expected.viewport);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(result, expected));
    EXPECT_EQ(detect_roi(result), detect_roi(expected));
}

// Binary swap re-associates "over"; the halves travel as rgba16f, which
// errs by under 1/16 of an 8-bit step per round, so only the final
// rounding to 8 bits can differ from the sequential one: by one step.
TEST_P(BinarySwapOddProcessCounts, AlphaIsWithinOneStepOfTheSequentialComposite) {
    const auto images = testing::alpha_images(GetParam(), {0, 0, 97, 61});
    const Image expected = composite_images(images, CompositeOp::alpha);
    const Image result = testing::run_schedule(schedule, images, CompositeOp::alpha);
    ASSERT_EQ(result.color.size(), expected.color.size());
    EXPECT_LE(testing::max_byte_difference(result, expected), 1);
}

TEST(BinarySwap, Rgba32fAlphaStaysFloat) {
    auto images = testing::alpha_images(5, {0, 0, 31, 17});
    for (Image& image : images) image = convert_color(image, ColorFormat::rgba32f);
    const Image expected = composite_images(images, CompositeOp::alpha);
    const Image result = testing::run_schedule(schedule, images, CompositeOp::alpha);
    ASSERT_EQ(result.color_format, ColorFormat::rgba32f);
    for (std::size_t i = 0; i < expected.color.size(); i += 4) {
        float a, b;
        std::memcpy(&a, result.color.data() + i, 4);
        std::memcpy(&b, expected.color.data() + i, 4);
        // Re-associating four "over"s of values in [0, 1] in float: a few
        // units of 2^-24.
        ASSERT_NEAR(a, b, 1e-6f) << i / 16;
    }
}

INSTANTIATE_TEST_SUITE_P(Participants, BinarySwapOddProcessCounts,
                         ::testing::Values(1, 2, 3, 4, 5, 7, 8));

TEST(BinarySwap, OddImageSizes) {
    // Fewer rows than participants leaves some bands empty.
    for (PixelViewport viewport :
         {PixelViewport{0, 0, 1, 1}, PixelViewport{3, 4, 5, 3}, PixelViewport{0, 0, 33, 7}}) {
        const auto images = testing::depth_images(7, viewport);
        const Image expected = composite_images(images, CompositeOp::depth);
        const Image result = testing::run_schedule(schedule, images, CompositeOp::depth, 2);
        EXPECT_EQ(result.color, expected.color);
        EXPECT_TRUE(testing::same_depth_bits(result, expected));
    }
}

TEST(BinarySwap, BlankTiles) {
    std::vector<Image> images(5, make_image({0, 0, 40, 30}, ColorFormat::rgba8, true));
    const Image result = testing::run_schedule(schedule, images, CompositeOp::depth);
    EXPECT_TRUE(result.roi.empty());
    EXPECT_EQ(result.color, images[0].color);
    EXPECT_EQ(result.depth, images[0].depth);
}

TEST(BinarySwap, OtherRanksLeaveTheirResultUntouched) {
    const auto images = testing::depth_images(5, {0, 0, 30, 20});
    const auto results = testing::run_schedule_ranks(schedule, images, CompositeOp::depth);
    for (std::size_t r = 1; r < results.size(); ++r) {
        EXPECT_TRUE(results[r].color.empty() && results[r].depth.empty()) << "rank " << r;
    }
}

TEST(BinarySwap, FailsOnEveryRankWhenOneImageIsBroken) {
    auto images = testing::depth_images(3, {0, 0, 10, 10});
    images[1].depth.clear();
    EXPECT_THROW(testing::run_schedule(schedule, images, CompositeOp::depth),
                 std::invalid_argument);
}

TEST(BinarySwap, ResultBuffersAreReusedAcrossFrames) {
    const auto first = testing::depth_images(3, {0, 0, 64, 48});
    auto second = first;
    std::swap(second[0], second[2]);
    // Rank 0 keeps one result across two frames; the second frame must
    // not show anything of the first.
    Image kept;
    const auto frame = [&](const std::vector<Image>& images) {
        run_participants(3, [&](Communicator& c) {
            Image scratch;
            binary_swap(c, images[static_cast<std::size_t>(c.rank())], CompositeOp::depth,
                        c.rank() == 0 ? kept : scratch);
        });
    };
    frame(first);
    const auto* buffer = kept.color.data();
    frame(second);
    EXPECT_EQ(kept.color.data(), buffer);
    const Image expected = composite_images(second, CompositeOp::depth);
    EXPECT_EQ(kept.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(kept, expected));
    EXPECT_EQ(kept.roi, expected.roi);
}

}  // namespace
}  // namespace tessera::composite
