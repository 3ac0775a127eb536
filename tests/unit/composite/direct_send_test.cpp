#include "tessera/composite/direct_send.hpp"

#include <gtest/gtest.h>

#include "schedule_harness.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/row_parallel.hpp"
#include "tessera/composite/tile_assembly.hpp"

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

TEST(DirectSend, OtherRanksHoldTheirBandOfTheComposite) {
    const PixelViewport viewport{2, 3, 41, 29};
    const auto images = testing::depth_images(5, viewport);
    const Image expected = composite_images(images, CompositeOp::depth);
    const auto results = testing::run_schedule_ranks(schedule, images, CompositeOp::depth);
    for (int r = 1; r < 5; ++r) {
        const int y0 = split_edge(r, 5, viewport.h);
        const PixelViewport band{viewport.x, viewport.y + y0, viewport.w,
                                 split_edge(r + 1, 5, viewport.h) - y0};
        const Image want = extract_tile(expected, band);
        const Image& got = results[static_cast<std::size_t>(r)];
        EXPECT_EQ(got.viewport, band) << "rank " << r;
        EXPECT_EQ(got.color, want.color) << "rank " << r;
        EXPECT_TRUE(testing::same_depth_bits(got, want)) << "rank " << r;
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
