// `compositing direct_send` (compositing.cpp) against the Fig. 9 routing
// written out by hand; what every schedule shares is in compositing_test.cpp.
#include <gtest/gtest.h>

#include <string>

#include "compositing_plans.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using namespace compositing_plans;

// Tile `tile` of `tiles`, counted from the top as the schedules split.
std::string stripe(int tile, int tiles) {
    const double top = 1 - static_cast<double>(tile) / tiles;
    const double bottom = 1 - static_cast<double>(tile + 1) / tiles;
    return "viewport [ 0 " + std::to_string(bottom) + " 1 " + std::to_string(top - bottom) + " ]";
}

// The part child `from` sends child `to`.
std::string part(int from, int to) {
    return "\"0:round0." + std::to_string(from) + "." + std::to_string(to) + "\"";
}

// The Fig. 9 routing written out by hand, as 3-node.DB.ds.eqc does: child 0
// draws on the destination channel, children 1..n-1 on channel2..n. n is a
// power of two so that the written decimals are the planner's fractions.
std::string explicit_form(int n) {
    std::string text =
        resources(n) + "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n";
    text += "compound { " + range(0, n);
    for (int j = 1; j < n; ++j)
        text += " outputframe { name " + part(0, j) + " " + stripe(j, n) + " }";
    text += " }\n";
    for (int i = 1; i < n; ++i) {
        text += "compound { channel \"channel" + std::to_string(i + 1) + "\"\n  compound { " +
                range(i, n);
        for (int j = 0; j < n; ++j) {
            if (j != i) text += " outputframe { name " + part(i, j) + " " + stripe(j, n) + " }";
        }
        text += " }\n";
        for (int k = 0; k < n; ++k) {
            if (k != i) text += "  inputframe { name " + part(k, i) + " }";
        }
        text += "  outputframe { name \"0:tile" + std::to_string(i) + "\" buffer [ COLOR ] " +
                stripe(i, n) + " } }\n";
    }
    for (int k = 1; k < n; ++k) text += "inputframe { name " + part(k, 0) + " }\n";
    for (int i = 1; i < n; ++i) text += "inputframe { name \"0:tile" + std::to_string(i) + "\" }\n";
    return text + "} } }\n";
}

TEST(DirectSend, ShorthandPlansTheSameTasksAsExplicitFramesForTwoChildren) {
    expect_same_tasks(plan(shorthand("direct_send", 2)), plan(explicit_form(2)),
                      FrameNames::compared);
}

TEST(DirectSend, ShorthandPlansTheSameTasksAsExplicitFramesForFourChildren) {
    expect_same_tasks(plan(shorthand("direct_send", 4)), plan(explicit_form(4)),
                      FrameNames::compared);
}

TEST(DirectSend, EachChannelCompositesItsOwnTileByDepth) {
    const FramePlan p = plan(shorthand("direct_send", 4));
    const ChannelPlan& second = p.channels.at(1);
    ASSERT_EQ(second.channel, "channel2");
    for (const PlanTask& task : second.tasks) {
        if (task.kind != TaskKind::assemble) continue;
        ASSERT_EQ(task.input_frames.size(), 3u);
        for (const FrameInput& input : task.input_frames) {
            EXPECT_EQ(input.op, CompositeOp::depth);
            EXPECT_EQ(input.pixel_viewport, (PixelViewport{0, 240, 640, 120}));
        }
    }
    // The destination assembles its own tile's partials, then the three finished tiles.
    const PlanTask& last = p.channels.at(0).tasks.back();
    ASSERT_EQ(last.kind, TaskKind::assemble);
    ASSERT_EQ(last.input_frames.size(), 6u);
    EXPECT_EQ(last.input_frames[3].op, CompositeOp::tile);
    EXPECT_EQ(last.input_frames[3].from_channel, "channel2");
}

TEST(DirectSend, DestinationThatOnlyCompositesGetsAllFinishedTiles) {
    const std::string text = resources(3) +
                             R"(compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]
                                compositing direct_send
                                compound { channel "channel2" range [ 0 .5 ] }
                                compound { channel "channel3" range [ .5 1 ] } } } })";
    const FramePlan p = plan(text);
    const PlanTask& last = p.channels.at(0).tasks.back();
    ASSERT_EQ(last.kind, TaskKind::assemble);
    ASSERT_EQ(last.input_frames.size(), 2u);
    EXPECT_EQ(last.input_frames[0].name, "0:tile0");
    EXPECT_EQ(last.input_frames[1].name, "0:tile1");
}

}  // namespace
}  // namespace tessera::core
