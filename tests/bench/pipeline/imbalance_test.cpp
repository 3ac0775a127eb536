// The load equalizer benchmark's figures, from hand-made frames.
#include "imbalance.hpp"

#include <gtest/gtest.h>

namespace tessera::bench {
namespace {

FrameRecord frame(std::uint64_t number, std::map<std::string, double> draws) {
    FrameRecord f;
    f.frame = number;
    f.channel_draw = std::move(draws);
    return f;
}

// Frames numbered from `first`, channels a and b drawing the given times.
std::map<std::uint64_t, FrameRecord> frames(std::uint64_t first,
                                            const std::vector<std::pair<double, double>>& times) {
    std::map<std::uint64_t, FrameRecord> out;
    for (const auto& [a, b] : times) {
        out.emplace(first, frame(first, {{"a", a}, {"b", b}}));
        ++first;
    }
    return out;
}

TEST(Imbalance, IsTheSlowestChannelOverTheFastest) {
    EXPECT_DOUBLE_EQ(*imbalance(frame(0, {{"a", .3}, {"b", .1}, {"c", .2}}), 3), 3.0);
}

TEST(Imbalance, NeedsEveryChannelAndATimeToDivideBy) {
    EXPECT_FALSE(imbalance(frame(0, {{"a", .3}, {"b", .1}}), 3));
    EXPECT_FALSE(imbalance(frame(0, {{"a", .3}, {"b", 0}}), 2));
    EXPECT_FALSE(imbalance(frame(0, {}), 0));
}

TEST(FramesToConverge, CountsFromTheFirstFrameSeenToTheFrameFromWhichAllStayWithin) {
    // Within at frame 11, out at 12, within from 13 on: converged after 3.
    const auto f = frames(10, {{4, 1}, {1.1, 1}, {2, 1}, {1.1, 1}, {1, 1.15}});
    EXPECT_EQ(frames_to_converge(f, 2, 1.15), 3u);
    EXPECT_EQ(first_within(f, 2, 1.15), 1u);
}

TEST(FramesToConverge, IsNothingWhenTheLastFrameIsOutside) {
    const auto f = frames(0, {{1, 1}, {1, 1}, {1.2, 1}});
    EXPECT_FALSE(frames_to_converge(f, 2, 1.15));
    EXPECT_EQ(first_within(f, 2, 1.15), 0u);
    EXPECT_FALSE(frames_to_converge({}, 2, 1.15));
}

TEST(FinalImbalance, AveragesTheLastFramesAndTheMedianIgnoresOneSpike) {
    const auto f = frames(0, {{9, 1}, {1, 1}, {1.2, 1}, {5, 1}});
    EXPECT_DOUBLE_EQ(*final_imbalance(f, 2, 3), (1 + 1.2 + 5) / 3);
    EXPECT_DOUBLE_EQ(*final_median_imbalance(f, 2, 3), 1.2);
    EXPECT_DOUBLE_EQ(*final_median_imbalance(f, 2, 2), (1.2 + 5) / 2);
    EXPECT_FALSE(final_imbalance({}, 2, 3));
}

TEST(SplitImbalance, IsTheSlowestChannelsMedianDrawOverTheFastestsAndIgnoresPreemptions) {
    // Over the last three frames a draws {1, 3, 1}, median 1, and b
    // {2, 1, 2}, median 2: the splits' ratio is 2, the frames' 2, 3, 2.
    const auto f = frames(0, {{9, 1}, {1, 2}, {3, 1}, {1, 2}});
    EXPECT_DOUBLE_EQ(*split_imbalance(f, 2, 3), 2.0);
    // Even splits, each channel preempted once: two frames' ratios are 3,
    // the splits' is 1.
    const auto even = frames(0, {{3, 1}, {1, 3}, {1, 1}});
    EXPECT_DOUBLE_EQ(*split_imbalance(even, 2, 3), 1.0);
    EXPECT_FALSE(split_imbalance(f, 3, 3)) << "a channel that never drew";
    EXPECT_FALSE(split_imbalance(frames(0, {{0, 1}}), 2, 1));
}

TEST(DrawSpread, IsEachChannelsSlowestDrawOverItsFastestInTheLastFrames) {
    const auto f = frames(0, {{9, 1}, {2, 1}, {1, 1.5}, {1.6, 1.2}});
    const auto spread = draw_spread(f, 3);
    ASSERT_EQ(spread.size(), 2u);
    EXPECT_DOUBLE_EQ(spread.at("a"), 2.0);
    EXPECT_DOUBLE_EQ(spread.at("b"), 1.5);
    // A channel that took no time has no ratio.
    EXPECT_EQ(draw_spread(frames(0, {{0, 1}, {1, 1}}), 2).count("a"), 0u);
    EXPECT_TRUE(draw_spread({}, 3).empty());
}

}  // namespace
}  // namespace tessera::bench
