#include "tessera/composite/direct_send.hpp"

#include <gtest/gtest.h>

#include <string>

#include "schedule_harness.hpp"
#include "tessera/composite/roi.hpp"

namespace tessera::composite {
namespace {

const testing::ScheduleFunction schedule = [](Communicator& c, const Image& local, CompositeOp op,
                                              Image& result, int threads) {
    direct_send(c, local, op, result, threads);
};

class DirectSendOddProcessCounts : public ::testing::TestWithParam<int> {};

TEST_P(DirectSendOddProcessCounts, DepthEqualsTheSequentialCompositeBitForBit) {
    const auto images = testing::depth_images(GetParam(), {0, 0, 97, 61});
    const Image expected = composite_images(images, CompositeOp::depth);
    const Image result = testing::run_schedule(schedule, images, CompositeOp::depth);
    EXPECT_EQ(result.viewport, expected.viewport);
    EXPECT_EQ(result.color, expected.color);
    EXPECT_TRUE(testing::same_depth_bits(result, expected));
    EXPECT_EQ(detect_roi(result), detect_roi(expected));
}

TEST_P(DirectSendOddProcessCounts, AlphaEqualsTheSequentialCompositeBitForBit) {
    const auto images = testing::alpha_images(GetParam(), {0, 0, 97, 61});
    const Image expected = composite_images(images, CompositeOp::alpha);
    const Image result = testing::run_schedule(schedule, images, CompositeOp::alpha);
    EXPECT_EQ(result.color, expected.color);
}

INSTANTIATE_TEST_SUITE_P(Participants, DirectSendOddProcessCounts,
                         ::testing::Values(1, 2, 3, 4, 5, 7, 8));

TEST(DirectSend, OddImageSizes) {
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

TEST(DirectSend, BlankTiles) {
    std::vector<Image> images(5, make_image({0, 0, 40, 30}, ColorFormat::rgba8, true));
    const Image result = testing::run_schedule(schedule, images, CompositeOp::depth);
    EXPECT_TRUE(result.roi.empty());
    EXPECT_EQ(result.color, images[0].color);
    EXPECT_EQ(result.depth, images[0].depth);
}

TEST(DirectSend, OtherRanksLeaveTheirResultUntouched) {
    const auto images = testing::depth_images(5, {0, 0, 30, 20});
    const auto results = testing::run_schedule_ranks(schedule, images, CompositeOp::depth);
    for (std::size_t r = 1; r < results.size(); ++r) {
        EXPECT_TRUE(results[r].color.empty() && results[r].depth.empty()) << "rank " << r;
    }
}

// 700 rows of 1000 pixels make bands of several steps each, and steps
// of uneven heights.
TEST(DirectSend, BandsOfManyStepsEqualTheSequentialComposite) {
    for (int participants : {2, 3}) {
        const auto depth = testing::depth_images(participants, {5, 7, 1000, 700});
        const Image expected = composite_images(depth, CompositeOp::depth);
        const Image result = testing::run_schedule(schedule, depth, CompositeOp::depth);
        EXPECT_EQ(result.color, expected.color) << participants;
        EXPECT_TRUE(testing::same_depth_bits(result, expected)) << participants;
        EXPECT_EQ(detect_roi(result), detect_roi(expected)) << participants;
        const auto alpha = testing::alpha_images(participants, {5, 7, 1000, 700});
        EXPECT_EQ(testing::run_schedule(schedule, alpha, CompositeOp::alpha).color,
                  composite_images(alpha, CompositeOp::alpha).color)
            << participants;
    }
}

TEST(DirectSend, RefusesAPartThatDoesNotCoverTheBand) {
    // Rank 1's image holds only the rows of rank 1's band.
    auto images = testing::depth_images(2, {0, 0, 16, 16});
    images[1] = testing::depth_images(2, {0, 8, 16, 8})[1];
    try {
        testing::run_schedule(schedule, images, CompositeOp::depth);
        FAIL() << "a part too small was accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()),
                  "direct_send: rank 1 sent part [0 8 16 8], which does not cover the band "
                  "[0 0 16 8]");
    }
}

TEST(DirectSend, RefusesItsOwnImageAsTheResult) {
    Image image = make_image({0, 0, 4, 4}, ColorFormat::rgba8, true);
    InMemoryNetwork network(1);
    EXPECT_THROW(direct_send(network.communicator(0), image, CompositeOp::depth, image),
                 std::invalid_argument);
}

TEST(DirectSend, FailsOnEveryRankWhenOneImageIsBroken) {
    auto images = testing::depth_images(3, {0, 0, 10, 10});
    images[1].depth.clear();
    EXPECT_THROW(testing::run_schedule(schedule, images, CompositeOp::depth),
                 std::invalid_argument);
}

TEST(DirectSend, ResultBuffersAreReusedAcrossFrames) {
    const auto first = testing::depth_images(3, {0, 0, 64, 48});
    auto second = first;
    std::swap(second[0], second[2]);
    // Rank 0 keeps one result across two frames; the second frame must
    // not show anything of the first.
    Image kept;
    const auto frame = [&](const std::vector<Image>& images) {
        run_participants(3, [&](Communicator& c) {
            Image scratch;
            direct_send(c, images[static_cast<std::size_t>(c.rank())], CompositeOp::depth,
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
