#include "tessera/core/planner.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "plan_tasks.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

using plan_tasks::first;
using plan_tasks::kinds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Resources shared by most tests: node1..node4 with one 800x600 window and
// channel each (channel1 on the application node), a canvas with one
// segment on channel1, and a mono view.
std::string config_with(const std::string& compounds, const std::string& view = "observer 0") {
    std::string nodes;
    for (int i = 1; i <= 4; ++i) {
        const std::string n = std::to_string(i);
        nodes += std::string(i == 1 ? "appNode" : "node") + " { name \"node" + n +
                 "\" pipe { name \"pipe" + n + "\" window { name \"window" + n +
                 "\" viewport [ 0 0 800 600 ] channel { name \"channel" + n + "\" } } } }\n";
    }
    return "#Equalizer 1.1 ascii\nserver { config {\n" + nodes +
           "observer { eye_base 0.06 }\nlayout { view { " + view +
           " } }\ncanvas { layout 0 wall { bottom_left [ -.8 -.6 -1 ] bottom_right [ .8 -.6 -1 ] "
           "top_left [ -.8 .6 -1 ] } segment { channel \"channel1\" } }\n" +
           compounds + "\n} }\n";
}

FramePlan plan(const std::string& text, const PlanRequest& request = {}) {
    return plan_frame(parse_config(text, "test.eqc"), request);
}

const ChannelPlan& channel(const FramePlan& plan, const std::string& name) {
    for (const ChannelPlan& c : plan.channels) {
        if (c.channel == name) return c;
    }
    throw std::runtime_error("no channel " + name + " in the plan");
}

bool has_channel(const FramePlan& plan, const std::string& name) {
    for (const ChannelPlan& c : plan.channels) {
        if (c.channel == name) return true;
    }
    return false;
}

using enum TaskKind;

TEST(Planner, LeafCompoundDoesAllItsTasksOnItsChannel) {
    const FramePlan p = plan(config_with("compound { channel ( segment 0 view 0 ) }"));
    ASSERT_EQ(p.channels.size(), 1u);
    const ChannelPlan& c = p.channels[0];
    EXPECT_EQ(c.channel, "channel1");
    EXPECT_EQ(c.node, "node1");
    EXPECT_EQ(c.pipe, "pipe1");
    EXPECT_EQ(c.window, "window1");
    // A leaf clears and draws; with no frames it neither reads back nor assembles.
    EXPECT_THAT(kinds(c), ElementsAre(clear, draw));
    EXPECT_EQ(c.tasks[1].pixel_viewport, (PixelViewport{0, 0, 800, 600}));
    EXPECT_EQ(c.tasks[1].buffers, BufferMask(Buffer::color));
    EXPECT_EQ(c.tasks[1].eye, Eye::cyclop);
    EXPECT_EQ(c.tasks[1].range, (Range{0, 1}));
    ASSERT_EQ(p.destinations.size(), 1u);
    EXPECT_EQ(p.destinations[0].size, (PixelViewport{0, 0, 800, 600}));
}

TEST(Planner, ChildrenWorkBeforeTheParentAssemblesAndNonLeafDoesNotDraw) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    // Root (non-leaf): clear, then its leaf child on the same channel, then assemble.
    EXPECT_THAT(kinds(channel(p, "channel1")), ElementsAre(clear, draw, assemble));
    EXPECT_THAT(kinds(channel(p, "channel2")), ElementsAre(clear, draw, readback));
}

TEST(Planner, ClearOfWhatWasJustClearedIsDropped) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR DEPTH ]
        compound { viewport [ 0 0 .5 1 ] buffer [ COLOR ] }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    // The root cleared color and depth of the whole channel; the child's
    // color clear of its half adds nothing.
    const ChannelPlan& c = channel(p, "channel1");
    ASSERT_THAT(kinds(c), ElementsAre(clear, draw, assemble));
    EXPECT_EQ(c.tasks[0].pixel_viewport, (PixelViewport{0, 0, 800, 600}));
}

TEST(Planner, ClearAfterADrawIsKept) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { range [ 0 .5 ] }
        compound { range [ .5 1 ] task [ CLEAR DRAW ] } })"));
    // Two passes on one channel: the second clear wipes the first draw, as written.
    EXPECT_THAT(kinds(channel(p, "channel1")), ElementsAre(clear, draw, clear, draw));
}

TEST(Planner, OutputFrameDefaultsToFrameDotChannelName) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" outputframe {} }
        inputframe { name "frame.channel2" } })"));
    EXPECT_EQ(first(channel(p, "channel2"), readback).output_frame, "frame.channel2");
    const PlanTask& assemble_task = first(channel(p, "channel1"), assemble);
    ASSERT_EQ(assemble_task.input_frames.size(), 1u);
    EXPECT_EQ(assemble_task.input_frames[0].name, "frame.channel2");
    EXPECT_EQ(assemble_task.input_frames[0].from_channel, "channel2");
}

TEST(Planner, SortFirstViewportsTileTheDestinationInPixels) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 1277, 601};
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .333 1 ] }
        compound { channel "channel2" viewport [ .333 0 .334 1 ] outputframe {} }
        compound { channel "channel3" viewport [ .667 0 .333 1 ] outputframe {} }
        inputframe { name "frame.channel2" } inputframe { name "frame.channel3" } })"),
                             request);
    const PixelViewport a = first(channel(p, "channel1"), draw).destination_viewport;
    const PixelViewport b = first(channel(p, "channel2"), draw).destination_viewport;
    const PixelViewport c = first(channel(p, "channel3"), draw).destination_viewport;
    EXPECT_EQ(a.x, 0);
    EXPECT_EQ(a.x + a.w, b.x);
    EXPECT_EQ(b.x + b.w, c.x);
    EXPECT_EQ(c.x + c.w, 1277);
    EXPECT_EQ(a.h, 601);
}

TEST(Planner, SourceChannelRendersItsTileAtItsOwnOriginAndTheFrameSaysWhereItLands) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    const PlanTask& draw_task = first(channel(p, "channel2"), draw);
    EXPECT_EQ(draw_task.pixel_viewport, (PixelViewport{0, 0, 400, 600}));
    EXPECT_EQ(draw_task.destination_viewport, (PixelViewport{400, 0, 400, 600}));
    const FrameInput& input = first(channel(p, "channel1"), assemble).input_frames.at(0);
    EXPECT_EQ(input.pixel_viewport, (PixelViewport{400, 0, 400, 600}));
    EXPECT_EQ(input.op, CompositeOp::tile);
}

TEST(Planner, SubViewportFrustumIsTheSubRectangleOfTheDestinationFrustum) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .25 1 ] }
        compound { channel "channel2" viewport [ .25 0 .75 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    const PlanFrustum whole = first(channel(p, "channel1"), clear).frustum;
    const PlanFrustum left = first(channel(p, "channel1"), draw).frustum;
    const PlanFrustum right = first(channel(p, "channel2"), draw).frustum;
    // The wall is 1.6 m wide at 1 m; at near .1 the frustum spans [-.08, .08].
    EXPECT_DOUBLE_EQ(whole.left, -.08);
    EXPECT_DOUBLE_EQ(whole.right, .08);
    EXPECT_DOUBLE_EQ(left.left, whole.left);
    EXPECT_EQ(left.right, right.left);  // shared edge, bit for bit
    EXPECT_DOUBLE_EQ(right.right, whole.right);
    EXPECT_NEAR(left.right, -.04, 1e-15);  // 200 of 800 pixels: a quarter of .16
}

TEST(Planner, ViewMatrixIsTheEyeViewTimesTheCamera) {
    PlanRequest request;
    request.camera = Camera{{0, 0, 5}, {0, 0, 0}, {0, 1, 0}};
    const FramePlan p = plan(config_with("compound { channel ( segment 0 view 0 ) }"), request);
    const Wall wall{{-.8, -.6, -1}, {.8, -.6, -1}, {-.8, .6, -1}};
    const EyeFrustum eye = eye_frustum(wall, {0, 0, 0}, .1, 100);
    const Matrix4 expected = multiply(eye.view_matrix, look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}));
    EXPECT_EQ(first(p.channels[0], draw).view_matrix, expected);
}

TEST(Planner, RangesComposeDownTheTree) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR DEPTH ]
        compound { range [ 0 .5 ] }
        compound { channel "channel2" range [ .5 1 ]
            compound { range [ 0 .5 ] outputframe { name "a" } }
            compound { channel "channel3" range [ .5 1 ] outputframe { name "b" } }
            inputframe { name "b" }
            outputframe { name "c" } }
        inputframe { name "c" } })"));
    EXPECT_EQ(first(channel(p, "channel1"), draw).range, (Range{0, .5}));
    EXPECT_EQ(first(channel(p, "channel2"), draw).range, (Range{.5, .75}));
    EXPECT_EQ(first(channel(p, "channel3"), draw).range, (Range{.75, 1}));
}

TEST(Planner, DifferentRangesWithDepthCompositeByDepth) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR DEPTH ]
        compound { range [ 0 .5 ] }
        compound { channel "channel2" range [ .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    const PlanTask& readback_task = first(channel(p, "channel2"), readback);
    EXPECT_EQ(readback_task.buffers, BufferMask(Buffer::color) | Buffer::depth);
    EXPECT_EQ(first(channel(p, "channel1"), assemble).input_frames.at(0).op, CompositeOp::depth);
}

TEST(Planner, ColorOnlyRangesBlendBackToFrontFromTheCamera) {
    const std::string text = config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" range [ 0 .5 ] outputframe {} }
        compound { channel "channel3" range [ .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } inputframe { name "frame.channel3" } })");
    PlanRequest request;
    request.data = DataLayout{{-1, -1, -1}, {1, 1, 1}, Axis::z};
    // The camera on +z sees range [.5 1] (z in [0, 1]) in front: [0 .5] goes first.
    request.camera = Camera{{0, 0, 10}, {0, 0, 0}, {0, 1, 0}};
    const auto inputs = first(channel(plan(text, request), "channel1"), assemble).input_frames;
    ASSERT_EQ(inputs.size(), 2u);
    EXPECT_EQ(inputs[0].op, CompositeOp::alpha);
    EXPECT_EQ(inputs[0].name, "frame.channel2");
    EXPECT_EQ(inputs[0].order, 0);
    EXPECT_EQ(inputs[1].name, "frame.channel3");
    EXPECT_EQ(inputs[1].order, 1);
    // From -z the order turns around.
    request.camera = Camera{{0, 0, -10}, {0, 0, 0}, {0, 1, 0}};
    const auto flipped = first(channel(plan(text, request), "channel1"), assemble).input_frames;
    EXPECT_EQ(flipped[0].name, "frame.channel3");
    EXPECT_EQ(flipped[1].name, "frame.channel2");
}

TEST(Planner, ReadbackReadsOnlyTheBuffersTheFrameNames) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR DEPTH ]
        compound { channel "channel2" outputframe { buffer [ COLOR ] } }
        inputframe { name "frame.channel2" } })"));
    EXPECT_EQ(first(channel(p, "channel2"), readback).buffers, BufferMask(Buffer::color));
}

TEST(Planner, OutputFrameViewportReadsBackPartOfTheCompound) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" outputframe { viewport [ 0 .5 1 .5 ] } }
        inputframe { name "frame.channel2" } })"));
    const PlanTask& task = first(channel(p, "channel2"), readback);
    EXPECT_EQ(task.pixel_viewport, (PixelViewport{0, 300, 800, 300}));
    EXPECT_EQ(task.destination_viewport, (PixelViewport{0, 300, 800, 300}));
}

TEST(Planner, CompoundOnTheConsumersChannelLeavesItsPixelsInPlace) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR DEPTH ]
        compound { range [ 0 .5 ] outputframe { name "own" } }
        compound { channel "channel2" range [ .5 1 ] outputframe {} }
        inputframe { name "own" } inputframe { name "frame.channel2" } })"));
    const ChannelPlan& c = channel(p, "channel1");
    EXPECT_THAT(kinds(c), ElementsAre(clear, draw, assemble));
    const auto& inputs = first(c, assemble).input_frames;
    ASSERT_EQ(inputs.size(), 1u);
    EXPECT_EQ(inputs[0].name, "frame.channel2");
}

TEST(Planner, FrameNobodyTakesIsNotReadBack) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" outputframe { name "unused" } } })"));
    EXPECT_THAT(kinds(channel(p, "channel2")), ElementsAre(clear, draw));
}

TEST(Planner, MonoViewRendersTheCyclopEyeOnly) {
    const FramePlan p = plan(config_with("compound { channel ( segment 0 view 0 ) }"));
    for (const PlanTask& task : p.channels[0].tasks) EXPECT_EQ(task.eye, Eye::cyclop);
}

TEST(Planner, StereoViewRendersLeftThenRightWithEyeOffsetFrusta) {
    const FramePlan p =
        plan(config_with("compound { channel ( segment 0 view 0 ) }", "mode STEREO observer 0"));
    const ChannelPlan& c = p.channels[0];
    ASSERT_THAT(kinds(c), ElementsAre(clear, draw, clear, draw));
    EXPECT_EQ(c.tasks[1].eye, Eye::left);
    EXPECT_EQ(c.tasks[3].eye, Eye::right);
    // Eyes 6 cm apart (the observer's eye_base): the left eye's frustum shifts right.
    const Wall wall{{-.8, -.6, -1}, {.8, -.6, -1}, {-.8, .6, -1}};
    EXPECT_EQ(c.tasks[1].frustum, eye_frustum(wall, {-.03, 0, 0}, .1, 100).frustum);
    EXPECT_EQ(c.tasks[3].frustum, eye_frustum(wall, {.03, 0, 0}, .1, 100).frustum);
}

TEST(Planner, CompoundEyeRestrictsAndNoTaskForAnEyeNotRendered) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { eye [ LEFT ] compound { channel "channel2" outputframe {} }
                   inputframe { name "frame.channel2" } }
        compound { eye [ RIGHT ] } })",
                                         "mode STEREO observer 0"));
    for (const PlanTask& task : channel(p, "channel2").tasks) EXPECT_EQ(task.eye, Eye::left);
    for (const PlanTask& task : channel(p, "channel1").tasks) {
        if (task.kind == draw) {
            EXPECT_EQ(task.eye, Eye::right);
        }
        if (task.kind == assemble) {
            EXPECT_EQ(task.eye, Eye::left);
        }
    }
}

// The paper's stereo form: eye passes as compounds on a channel of no view,
// which has no mono or stereo mode to follow.
std::string viewless_config(const std::string& children) {
    return R"(server { config {
        appNode { pipe { window { viewport [ 0 0 640 480 ] channel { name "channel1" } } } }
        compound { channel "channel1"
            wall { bottom_left [ -.64 -.48 -1 ] bottom_right [ .64 -.48 -1 ] top_left [ -.64 .48 -1 ] }
            )" +
           children + " } } }";
}

TEST(Planner, AChannelOfNoViewShowsTheEyesItsCompoundsName) {
    const FramePlan p =
        plan(viewless_config("compound { eye [ LEFT ] } compound { eye [ RIGHT ] }"));
    const ChannelPlan& c = channel(p, "channel1");
    ASSERT_THAT(kinds(c), ElementsAre(clear, draw, clear, draw));
    EXPECT_EQ(c.tasks[1].eye, Eye::left);
    EXPECT_EQ(c.tasks[3].eye, Eye::right);
    // Equalizer's default eye base, 5 cm, without an observer to set one.
    const Wall wall{{-.64, -.48, -1}, {.64, -.48, -1}, {-.64, .48, -1}};
    EXPECT_EQ(c.tasks[1].frustum, eye_frustum(wall, {-.025, 0, 0}, .1, 100).frustum);
    EXPECT_EQ(c.tasks[3].frustum, eye_frustum(wall, {.025, 0, 0}, .1, 100).frustum);
    // Naming no eye, it shows the cyclop eye alone.
    const FramePlan mono = plan(viewless_config("compound { }"));
    for (const PlanTask& task : channel(mono, "channel1").tasks) EXPECT_EQ(task.eye, Eye::cyclop);
}

TEST(Planner, CyclopOnlyCompoundDoesNothingInAStereoView) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" eye [ CYCLOP ] outputframe {} }
        inputframe { name "frame.channel2" } })",
                                         "mode STEREO observer 0"));
    EXPECT_FALSE(has_channel(p, "channel2"));
}

TEST(Planner, ExplicitTasksReplaceTheDefaults) {
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { channel "channel2" task [ DRAW READBACK ] outputframe {} }
        inputframe { name "frame.channel2" } })"));
    EXPECT_THAT(kinds(channel(p, "channel2")), ElementsAre(draw, readback));
}

TEST(Planner, SwapBarrierGathersTheChannelsThatNameIt) {
    const FramePlan p = plan(config_with(R"(
        compound { channel ( segment 0 view 0 ) swapbarrier { name "s" } }
        compound { channel "channel2" swapbarrier { name "s" } }
        compound { channel "channel3" task [ ] swapbarrier { name "s" } }
        compound { channel "channel4" })"));
    ASSERT_EQ(p.swap_barriers.size(), 1u);
    // A compound without tasks still swaps its window with the others,
    // and is no destination: it shows nothing.
    EXPECT_THAT(p.swap_barriers[0], ElementsAre("channel1", "channel2", "channel3"));
    ASSERT_EQ(p.destinations.size(), 3u);
    EXPECT_EQ(p.destinations[1].channel, "channel2");
    EXPECT_EQ(p.destinations[2].channel, "channel4");
}

TEST(Planner, SegmentWithoutCompoundGetsOneDrawingTheWholeView) {
    const FramePlan p = plan(config_with(R"(compound { channel "channel2" })"));
    ASSERT_EQ(p.destinations.size(), 2u);
    EXPECT_EQ(p.destinations[1].channel, "channel1");
    EXPECT_THAT(kinds(channel(p, "channel1")), ElementsAre(clear, draw));
}

TEST(Planner, WindowOverrideSetsEveryWindowSize) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 1280, 1024};
    const FramePlan p = plan(config_with("compound { channel ( segment 0 view 0 ) }"), request);
    EXPECT_EQ(p.channels[0].window_size, (PixelViewport{0, 0, 1280, 1024}));
    EXPECT_EQ(p.destinations[0].size, (PixelViewport{0, 0, 1280, 1024}));
}

TEST(Planner, FractionalWindowViewportIsAFractionOfTheScreen) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config { appNode { pipe { window { viewport [ .25 .25 .5 .5 ] channel { name "c" } } } }
    compound { channel "c" } } })";
    PlanRequest request;
    request.screen = PixelViewport{0, 0, 1000, 800};
    const FramePlan p = plan(text, request);
    EXPECT_EQ(p.channels[0].window_size, (PixelViewport{0, 0, 500, 400}));
    // Unnamed resources are named by kind and position.
    EXPECT_EQ(p.channels[0].node, "node0");
    EXPECT_EQ(p.channels[0].window, "window0");
}

TEST(Planner, CompoundWithoutChannelGroupsDestinations) {
    const FramePlan p = plan(config_with(R"(compound { buffer [ COLOR DEPTH ]
        compound { channel "channel2" } compound { channel "channel3" } })"));
    // Two destinations from the group, one implicit for the canvas segment.
    ASSERT_EQ(p.destinations.size(), 3u);
    EXPECT_EQ(first(channel(p, "channel3"), draw).buffers,
              BufferMask(Buffer::color) | Buffer::depth);
}

TEST(Planner, FrameFromAnotherDestinationLandsAtTheConsumersOrigin) {
    const FramePlan p = plan(config_with(R"(compound {
        compound { channel "channel2" outputframe { name "right" viewport [ .5 0 .5 1 ] } }
        compound { channel "channel3" task [ CLEAR ASSEMBLE ] viewport [ 0 0 .5 1 ]
                   inputframe { name "right" } } })"));
    const FrameInput& input = first(channel(p, "channel3"), assemble).input_frames.at(0);
    EXPECT_EQ(input.pixel_viewport, (PixelViewport{0, 0, 400, 600}));
    EXPECT_EQ(first(channel(p, "channel2"), readback).pixel_viewport,
              (PixelViewport{400, 0, 400, 600}));
}

TEST(Planner, CompoundLargerThanItsChannelClearsOnlyWhatTheChannelHas) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config { appNode {
  pipe { window { viewport [ 0 0 400 300 ] channel { name "dest" } }
         window { viewport [ 0 0 200 300 ] channel { name "half" } } } }
  compound { channel "dest"
    compound { channel "half" compound { viewport [ 0 0 .5 1 ] outputframe {} } }
    inputframe { name "frame.half" } } } })";
    const FramePlan p = plan(text);
    const ChannelPlan& half = channel(p, "half");
    // The outer compound's clear is cut to the channel and covers the inner one's.
    EXPECT_THAT(kinds(half), ElementsAre(clear, draw, readback));
    EXPECT_EQ(half.tasks[0].pixel_viewport, (PixelViewport{0, 0, 200, 300}));
    EXPECT_EQ(half.tasks[1].pixel_viewport, (PixelViewport{0, 0, 200, 300}));
}

TEST(Planner, ChannelTooSmallForWhatItDrawsIsAnError) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config { appNode {
  pipe { window { viewport [ 0 0 400 300 ] channel { name "dest" } }
         window { viewport [ 0 0 200 300 ] channel { name "half" } } } }
  compound { channel "dest" compound { channel "half" outputframe {} }
    inputframe { name "frame.half" } } } })";
    try {
        plan(text);
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("channel half is 200x300 pixels, too small"));
    }
}

TEST(Planner, ChannelViewportInPixelsIsReadAsPixels) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config { appNode { pipe { window { viewport [ 0 0 800 400 ]
    channel { name "c" viewport [ 400 0 400 400 ] } } } }
  compound { channel "c" } } })";
    EXPECT_EQ(first(plan(text).channels.at(0), draw).pixel_viewport,
              (PixelViewport{400, 0, 400, 400}));
}

TEST(Planner, HeadMountedWallMovesWithTheHead) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config { appNode { pipe { window { viewport [ 0 0 100 100 ] channel { name "c" } } } }
  compound { channel "c" wall { bottom_left [ -1 -1 -1 ] bottom_right [ 1 -1 -1 ]
                                top_left [ -1 1 -1 ] type HMD } } } })";
    PlanRequest request;
    request.head = translation({3, 0, 0});
    const PlanTask& moved = first(plan(text, request).channels.at(0), draw);
    // The wall and the eye move together: the frustum is the untracked one.
    EXPECT_EQ(moved.frustum, first(plan(text).channels.at(0), draw).frustum);
}

TEST(Planner, FrameNumberIsCarried) {
    PlanRequest request;
    request.frame = 42;
    EXPECT_EQ(plan(config_with("compound { channel ( segment 0 view 0 ) }"), request).frame, 42u);
}

TEST(Planner, SamePlanForTheSameInput) {
    const std::string text = config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe {} }
        inputframe { name "frame.channel2" } })");
    const FramePlan a = plan(text);
    const FramePlan b = plan(text);
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (std::size_t i = 0; i < a.channels.size(); ++i) {
        ASSERT_EQ(a.channels[i].tasks.size(), b.channels[i].tasks.size());
        for (std::size_t t = 0; t < a.channels[i].tasks.size(); ++t) {
            EXPECT_EQ(a.channels[i].tasks[t].pixel_viewport, b.channels[i].tasks[t].pixel_viewport);
            EXPECT_EQ(a.channels[i].tasks[t].frustum, b.channels[i].tasks[t].frustum);
            EXPECT_EQ(a.channels[i].tasks[t].view_matrix, b.channels[i].tasks[t].view_matrix);
        }
    }
}

TEST(Planner, UnknownChannelNamesThePlace) {
    try {
        plan(
            config_with("compound { channel ( segment 0 view 0 ) compound { channel \"nope\" } }"));
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("test.eqc:"));
        EXPECT_THAT(error.what(), HasSubstr("unknown channel \"nope\""));
    }
}

TEST(Planner, InputFrameWithoutProducerIsAnError) {
    EXPECT_THROW(plan(config_with(
                     "compound { channel ( segment 0 view 0 ) inputframe { name \"ghost\" } }")),
                 ConfigError);
}

TEST(Planner, ViewportBeyondItsParentNamesThePlaceEvenUnvalidated) {
    try {
        plan(config_with(
            "compound { channel ( segment 0 view 0 ) compound { viewport [ .5 0 .8 1 ] } }"));
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("test.eqc:"));
        EXPECT_THAT(error.what(), HasSubstr("viewport"));
    }
}

TEST(Planner, BadNearFarIsRefused) {
    PlanRequest request;
    request.near = 10;
    request.far = 1;
    EXPECT_THROW(plan(config_with("compound { channel ( segment 0 view 0 ) }"), request),
                 std::invalid_argument);
}

TEST(Planner, AnInteractiveFrameAtHalfResolutionTilesHalfTheDestination) {
    const std::string text = config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] outputframe { name "left" } }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe { name "right" } }
        inputframe { name "left" } inputframe { name "right" } })");
    PlanRequest request;
    request.resolution_scale = .5;
    request.interactive = true;
    const FramePlan p = plan(text, request);
    EXPECT_TRUE(p.interactive);
    ASSERT_EQ(p.destinations.size(), 1u);
    EXPECT_EQ(p.destinations[0].size, (PixelViewport{0, 0, 400, 300}));
    const PlanTask& right = first(channel(p, "channel2"), draw);
    EXPECT_EQ(right.pixel_viewport, (PixelViewport{0, 0, 200, 300}));
    EXPECT_EQ(right.destination_viewport, (PixelViewport{200, 0, 200, 300}));
    EXPECT_EQ(channel(p, "channel2").window_size, (PixelViewport{0, 0, 800, 600}));
    // The same view, fewer pixels: the frusta do not change.
    const FramePlan full = plan(text);
    EXPECT_FALSE(full.interactive);
    EXPECT_EQ(right.frustum, first(channel(full, "channel2"), draw).frustum);
}

// Frames bring their depth to the destination when asked, for effects on
// the composited frame; how they composite is still the config's to say.
TEST(Planner, DestinationDepthReadsBackDepthAndKeepsEachCompositeOp) {
    const std::string tiles = config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] }
        compound { channel "channel2" viewport [ .5 0 .5 1 ] outputframe { name "right" } }
        inputframe { name "right" } })");
    const std::string slabs = config_with(R"(compound { channel ( segment 0 view 0 )
        buffer [ COLOR ]
        compound { range [ 0 .5 ] }
        compound { channel "channel2" range [ .5 1 ] outputframe { name "back" } }
        inputframe { name "back" } })");
    PlanRequest request;
    request.destination_depth = true;
    for (const auto& [text, op] :
         {std::pair{tiles, CompositeOp::tile}, std::pair{slabs, CompositeOp::alpha}}) {
        EXPECT_FALSE(first(channel(plan(text), "channel2"), readback).buffers.has(Buffer::depth));
        const FramePlan p = plan(text, request);
        const PlanTask& read = first(channel(p, "channel2"), readback);
        EXPECT_TRUE(read.buffers.has(Buffer::color));
        EXPECT_TRUE(read.buffers.has(Buffer::depth));
        EXPECT_EQ(first(channel(p, "channel1"), assemble).input_frames.at(0).op, op);
    }
}

TEST(Planner, CompoundPathJoinsIndices) {
    const std::vector<int> indices{0, 2, 1};
    EXPECT_EQ(compound_path(indices), "0/2/1");
    const FramePlan p = plan(config_with(R"(compound { channel ( segment 0 view 0 )
        compound { viewport [ 0 0 .5 1 ] } compound { viewport [ .5 0 .5 1 ] } })"));
    EXPECT_EQ(p.channels[0].tasks[0].compound, "0");
    EXPECT_EQ(p.channels[0].tasks.back().compound, "0/1");
}

}  // namespace
}  // namespace tessera::core
