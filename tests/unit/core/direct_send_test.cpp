// The `compositing direct_send` shorthand (direct_send.cpp), seen through
// the plans it gives.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::ElementsAre;

std::string resources(int nodes) {
    std::string text = "#Equalizer 1.1 ascii\nserver { config {\n";
    for (int i = 1; i <= nodes; ++i) {
        const std::string n = std::to_string(i);
        text += std::string(i == 1 ? "appNode" : "node") + " { name \"node" + n +
                "\" pipe { window { viewport [ 0 0 640 480 ] channel { name \"channel" + n +
                "\" } } } }\n";
    }
    return text +
           "observer {} layout { view { observer 0 } }\n"
           "canvas { layout 0 wall {} segment { channel \"channel1\" } }\n";
}

std::string stripe(int tile, int tiles) {
    const double start = static_cast<double>(tile) / tiles;
    const double end = static_cast<double>(tile + 1) / tiles;
    return "viewport [ 0 " + std::to_string(start) + " 1 " + std::to_string(end - start) + " ]";
}

std::string range(int i, int n) {
    return "range [ " + std::to_string(static_cast<double>(i) / n) + " " +
           std::to_string(static_cast<double>(i + 1) / n) + " ]";
}

std::string tile(int tile, int child) {
    return "\"0:tile" + std::to_string(tile) + "." + std::to_string(child) + "\"";
}

// The Fig. 9 routing written out by hand, as 3-node.DB.ds.eqc does: child 0
// draws on the destination channel, children 1..n-1 on channel2..n. n is a
// power of two so that the written decimals are the planner's fractions.
std::string explicit_form(int n) {
    std::string text =
        resources(n) + "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n";
    text += "compound { " + range(0, n);
    for (int j = 1; j < n; ++j)
        text += " outputframe { name " + tile(j, 0) + " " + stripe(j, n) + " }";
    text += " }\n";
    for (int i = 1; i < n; ++i) {
        text += "compound { channel \"channel" + std::to_string(i + 1) + "\"\n  compound { " +
                range(i, n);
        for (int j = 0; j < n; ++j) {
            if (j != i) text += " outputframe { name " + tile(j, i) + " " + stripe(j, n) + " }";
        }
        text += " }\n";
        for (int k = 0; k < n; ++k) {
            if (k != i) text += "  inputframe { name " + tile(i, k) + " }";
        }
        text += "  outputframe { name \"0:tile" + std::to_string(i) + "\" buffer [ COLOR ] " +
                stripe(i, n) + " } }\n";
    }
    for (int k = 1; k < n; ++k) text += "inputframe { name " + tile(0, k) + " }\n";
    for (int i = 1; i < n; ++i) text += "inputframe { name \"0:tile" + std::to_string(i) + "\" }\n";
    return text + "} } }\n";
}

std::string shorthand(int n) {
    std::string text = resources(n) +
                       "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n"
                       "compositing direct_send\n";
    text += "compound { " + range(0, n) + " }\n";
    for (int i = 1; i < n; ++i) {
        text +=
            "compound { channel \"channel" + std::to_string(i + 1) + "\" " + range(i, n) + " }\n";
    }
    return text + "} } }\n";
}

FramePlan plan(const std::string& text) { return plan_frame(parse_config(text, "ds.eqc"), {}); }

void expect_same_tasks(const FramePlan& a, const FramePlan& b) {
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (std::size_t c = 0; c < a.channels.size(); ++c) {
        const auto& x = a.channels[c].tasks;
        const auto& y = b.channels[c].tasks;
        ASSERT_EQ(x.size(), y.size()) << a.channels[c].channel;
        for (std::size_t t = 0; t < x.size(); ++t) {
            SCOPED_TRACE(a.channels[c].channel + " task " + std::to_string(t));
            EXPECT_EQ(x[t].kind, y[t].kind);
            EXPECT_EQ(x[t].pixel_viewport, y[t].pixel_viewport);
            EXPECT_EQ(x[t].destination_viewport, y[t].destination_viewport);
            EXPECT_EQ(x[t].frustum, y[t].frustum);
            EXPECT_EQ(x[t].view_matrix, y[t].view_matrix);
            EXPECT_EQ(x[t].range, y[t].range);
            EXPECT_EQ(x[t].eye, y[t].eye);
            EXPECT_EQ(x[t].buffers, y[t].buffers);
            EXPECT_EQ(x[t].output_frame, y[t].output_frame);
            ASSERT_EQ(x[t].input_frames.size(), y[t].input_frames.size());
            for (std::size_t i = 0; i < x[t].input_frames.size(); ++i) {
                EXPECT_EQ(x[t].input_frames[i].name, y[t].input_frames[i].name);
                EXPECT_EQ(x[t].input_frames[i].from_channel, y[t].input_frames[i].from_channel);
                EXPECT_EQ(x[t].input_frames[i].op, y[t].input_frames[i].op);
                EXPECT_EQ(x[t].input_frames[i].order, y[t].input_frames[i].order);
                EXPECT_EQ(x[t].input_frames[i].pixel_viewport, y[t].input_frames[i].pixel_viewport);
            }
        }
    }
}

TEST(DirectSend, ShorthandPlansTheSameTasksAsExplicitFramesForTwoChildren) {
    expect_same_tasks(plan(shorthand(2)), plan(explicit_form(2)));
}

TEST(DirectSend, ShorthandPlansTheSameTasksAsExplicitFramesForFourChildren) {
    expect_same_tasks(plan(shorthand(4)), plan(explicit_form(4)));
}

TEST(DirectSend, EachChannelCompositesItsOwnTileByDepth) {
    const FramePlan p = plan(shorthand(4));
    const ChannelPlan& second = p.channels.at(1);
    ASSERT_EQ(second.channel, "channel2");
    for (const PlanTask& task : second.tasks) {
        if (task.kind != TaskKind::assemble) continue;
        ASSERT_EQ(task.input_frames.size(), 3u);
        for (const FrameInput& input : task.input_frames) {
            EXPECT_EQ(input.op, CompositeOp::depth);
            EXPECT_EQ(input.pixel_viewport, (PixelViewport{0, 120, 640, 120}));
        }
    }
    // The destination assembles its own tile's partials, then the three finished tiles.
    const PlanTask& last = p.channels.at(0).tasks.back();
    ASSERT_EQ(last.kind, TaskKind::assemble);
    ASSERT_EQ(last.input_frames.size(), 6u);
    EXPECT_EQ(last.input_frames[3].op, CompositeOp::tile);
    EXPECT_EQ(last.input_frames[3].from_channel, "channel2");
}

TEST(DirectSend, TasksKeepTheConfigsCompoundPaths) {
    const FramePlan p = plan(shorthand(2));
    std::set<std::string> paths;
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) paths.insert(task.compound);
    }
    EXPECT_THAT(paths, ElementsAre("0", "0/0", "0/1"));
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

TEST(DirectSend, TwoChildrenOnOneChannelAreRefused) {
    const std::string text = resources(2) +
                             R"(compound { channel ( segment 0 view 0 ) compositing direct_send
                                compound { channel "channel2" range [ 0 .5 ] }
                                compound { channel "channel2" range [ .5 1 ] } } } })";
    EXPECT_THROW(plan(text), ConfigError);
}

}  // namespace
}  // namespace tessera::core
