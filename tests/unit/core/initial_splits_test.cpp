#include "tessera/core/initial_splits.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {
namespace {

using ::testing::ElementsAre;
using Mode = Equalizer::Mode;

TEST(InitialSplit, DbGivesEvenRanges) {
    const EqualizerSplit split = initial_split(Mode::db, 4);
    EXPECT_THAT(split.ranges,
                ElementsAre(Range{0, .25}, Range{.25, .5}, Range{.5, .75}, Range{.75, 1}));
    EXPECT_TRUE(split.viewports.empty());
}

TEST(InitialSplit, VerticalGivesColumnsAndHorizontalRows) {
    EXPECT_THAT(initial_split(Mode::vertical, 2).viewports,
                ElementsAre(Viewport{0, 0, .5, 1}, Viewport{.5, 0, .5, 1}));
    EXPECT_THAT(initial_split(Mode::horizontal, 2).viewports,
                ElementsAre(Viewport{0, 0, 1, .5}, Viewport{0, .5, 1, .5}));
}

TEST(InitialSplit, TwoDHalvesAlternatelyAlongXAndY) {
    EXPECT_THAT(initial_split(Mode::two_d, 4).viewports,
                ElementsAre(Viewport{0, 0, .5, .5}, Viewport{0, .5, .5, .5},
                            Viewport{.5, 0, .5, .5}, Viewport{.5, .5, .5, .5}));
    const auto three = initial_split(Mode::two_d, 3).viewports;
    ASSERT_EQ(three.size(), 3u);
    EXPECT_DOUBLE_EQ(three[0].w, 1.0 / 3);
    EXPECT_DOUBLE_EQ(three[1].h, .5);
}

// Seeded: N children of a 2D split tile a 1277x719 parent exactly in pixels,
// and N DB ranges partition [0 1] edge to edge.
TEST(InitialSplit, EverySplitPartitionsItsParent) {
    const PixelViewport parent{0, 0, 1277, 719};
    for (std::size_t n = 1; n <= 9; ++n) {
        for (const Mode mode : {Mode::two_d, Mode::vertical, Mode::horizontal}) {
            std::vector<int> owner(static_cast<std::size_t>(parent.w * parent.h), -1);
            long long area = 0;
            const auto split = initial_split(mode, n);
            ASSERT_EQ(split.viewports.size(), n);
            for (std::size_t i = 0; i < n; ++i) {
                const PixelViewport tile = apply_viewport(parent, split.viewports[i]);
                area += tile.area();
                for (int y = tile.y; y < tile.y + tile.h; ++y) {
                    for (int x = tile.x; x < tile.x + tile.w; ++x) {
                        auto& cell = owner[static_cast<std::size_t>(y * parent.w + x)];
                        ASSERT_EQ(cell, -1) << "overlap at " << x << "," << y;
                        cell = static_cast<int>(i);
                    }
                }
            }
            EXPECT_EQ(area, parent.area()) << n << " children";
        }
        const auto ranges = initial_split(Mode::db, n).ranges;
        ASSERT_EQ(ranges.size(), n);
        EXPECT_EQ(ranges.front().start, 0);
        EXPECT_EQ(ranges.back().end, 1);
        for (std::size_t i = 1; i < n; ++i) EXPECT_EQ(ranges[i - 1].end, ranges[i].start);
    }
}

Compound with_children(std::size_t n, Mode mode) {
    Compound compound;
    Equalizer equalizer;
    equalizer.mode = mode;
    compound.equalizers.push_back(equalizer);
    compound.children.resize(n);
    return compound;
}

TEST(ApplySplits, WithoutStateTheChildrenGetTheInitialSplit) {
    Compound compound = with_children(2, Mode::db);
    std::vector<int> path{0};
    apply_splits(compound, path, {});
    EXPECT_EQ(compound.children[0].range, (Range{0, .5}));
    EXPECT_EQ(compound.children[1].range, (Range{.5, 1}));
}

TEST(ApplySplits, StateKeyedByCompoundPathOverridesTheInitialSplit) {
    Compound root;
    root.children.push_back(with_children(2, Mode::vertical));
    std::map<std::string, EqualizerSplit> splits;
    splits["0/0"].viewports = {{0, 0, .3, 1}, {.3, 0, .7, 1}};
    std::vector<int> path{0};
    apply_splits(root, path, splits);
    EXPECT_EQ(root.children[0].children[1].viewport, (Viewport{.3, 0, .7, 1}));
}

TEST(ApplySplits, StateOfTheWrongShapeIsRefused) {
    Compound compound = with_children(3, Mode::db);
    std::map<std::string, EqualizerSplit> splits;
    splits["0"].ranges = {{0, .5}, {.5, 1}};
    std::vector<int> path{0};
    EXPECT_THROW(apply_splits(compound, path, splits), std::invalid_argument);
    splits["0"].ranges = {{0, .5}, {.5, .7}, {.7, 1.5}};
    EXPECT_THROW(apply_splits(compound, path, splits), std::invalid_argument);
}

TEST(ApplySplits, LoadEqualizerConfigPlansWithEvenStripes) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 900 300 ] channel { name "c1" } } } }
  node { pipe { window { viewport [ 0 0 900 300 ] channel { name "c2" } } } }
  node { pipe { window { viewport [ 0 0 900 300 ] channel { name "c3" } } } }
  compound { channel "c1" load_equalizer { mode VERTICAL }
    compound {} compound { channel "c2" outputframe {} } compound { channel "c3" outputframe {} }
    inputframe { name "frame.c2" } inputframe { name "frame.c3" } } } })";
    const FramePlan plan = plan_frame(parse_config(text, "lb.eqc"), {});
    ASSERT_EQ(plan.channels.size(), 3u);
    // The root's clear covers the first child's; the child draws next.
    EXPECT_EQ(plan.channels[0].tasks[1].destination_viewport, (PixelViewport{0, 0, 300, 300}));
    EXPECT_EQ(plan.channels[1].tasks[1].destination_viewport, (PixelViewport{300, 0, 300, 300}));
    EXPECT_EQ(plan.channels[2].tasks[1].destination_viewport, (PixelViewport{600, 0, 300, 300}));
}

// A compound taken out of the frame takes the frames it sent with it, by
// their default name too (`frame.<channel>` of the channel it inherits),
// and only those no other compound still sends.
TEST(ApplyUsage, ACompoundTakenOutTakesItsFramesFromTheInputs) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 64 48 ] channel { name "c1" } }
                   window { viewport [ 0 0 64 48 ] channel { name "c2" } }
                   window { viewport [ 0 0 64 48 ] channel { name "c3" } } } }
  compound { channel "c1"
    compound { channel "c2" compound { outputframe {} } }
    compound { channel "c3" viewport [ 0 0 .5 1 ] outputframe { name "shared" } }
    compound { channel "c2" viewport [ .5 0 .5 1 ] outputframe { name "shared" } }
    inputframe { name "frame.c2" }
    inputframe { name "shared" } } } }
)";
    Compound compound = parse_config(text, "usage.eqc").configs.front().compounds.front();
    apply_usage(compound, "0", {{"0/0/0", 0}, {"0/1", 0}});
    EXPECT_TRUE(compound.children[0].children[0].output_frames.empty());
    EXPECT_TRUE(compound.children[1].output_frames.empty());
    ASSERT_EQ(compound.input_frames.size(), 1u) << "frame.c2 went, shared is still sent by c2";
    EXPECT_EQ(compound.input_frames[0].name, "shared");
}

}  // namespace
}  // namespace tessera::core
