// Destination channels (destination.cpp): canvas x segment x layout x view,
// seen through the plans they give.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

// Two 1000x500 channels showing the two halves of a 2 m x 0.5 m canvas.
std::string config_with(const std::string& layouts, const std::string& canvas_extra,
                        const std::string& compounds) {
    return R"(#Equalizer 1.1 ascii
server { config {
  appNode { name "n1" pipe { window { viewport [ 0 0 1000 500 ] channel { name "left" } } } }
  node { name "n2" pipe { window { viewport [ 0 0 1000 500 ] channel { name "right" } } } }
  observer {}
)" + layouts +
           R"(
  canvas { layout 0 )" +
           canvas_extra + R"(
    wall { bottom_left [ -1 -.25 -1 ] bottom_right [ 1 -.25 -1 ] top_left [ -1 .25 -1 ] }
    segment { channel "left" viewport [ 0 0 .5 1 ] }
    segment { channel "right" viewport [ .5 0 .5 1 ] } }
)" + compounds +
           "\n} }\n";
}

FramePlan plan(const std::string& text) { return plan_frame(parse_config(text, "d.eqc"), {}); }

const Wall canvas_wall{{-1, -.25, -1}, {1, -.25, -1}, {-1, .25, -1}};

TEST(Destination, SegmentChannelShowsItsPartOfTheCanvasWall) {
    const FramePlan p = plan(config_with("layout { view { observer 0 } }", "",
                                         "compound { channel ( segment 1 view 0 ) }"));
    ASSERT_EQ(p.destinations.size(), 2u);  // segment 0 gets an implicit compound
    const PlanTask& draw = p.channels.at(1).tasks.at(1);
    EXPECT_EQ(p.channels[1].channel, "right");
    const Wall half = sub_wall(canvas_wall, {.5, 0, .5, 1});
    EXPECT_EQ(draw.frustum, eye_frustum(half, {0, 0, 0}, .1, 100).frustum);
}

TEST(Destination, ViewCoveringPartOfASegmentGetsThatPartOfTheChannel) {
    const FramePlan p = plan(config_with(
        "layout { view { observer 0 viewport [ .25 0 .5 1 ] } }", "",
        "compound { channel ( segment 0 view 0 ) } compound { channel ( segment 1 view 0 ) }"));
    ASSERT_EQ(p.destinations.size(), 2u);
    // The view covers canvas x in [.25 .75]: the right half of "left", the left half of "right".
    EXPECT_EQ(p.destinations[0].pixel_viewport, (PixelViewport{500, 0, 500, 500}));
    EXPECT_EQ(p.destinations[1].pixel_viewport, (PixelViewport{0, 0, 500, 500}));
    const PlanTask& draw = p.channels.at(0).tasks.at(1);
    EXPECT_EQ(draw.pixel_viewport, (PixelViewport{500, 0, 500, 500}));
    EXPECT_EQ(draw.destination_viewport, (PixelViewport{0, 0, 500, 500}));
    const Wall part = sub_wall(canvas_wall, {.25, 0, .25, 1});
    const PlanFrustum expected = eye_frustum(part, {0, 0, 0}, .1, 100).frustum;
    EXPECT_NEAR(draw.frustum.left, expected.left, 1e-15);
    EXPECT_NEAR(draw.frustum.right, expected.right, 1e-15);
}

TEST(Destination, SegmentWallOverridesTheCanvasWall) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 100 100 ] channel { name "c" } } } }
  observer {} layout { view { observer 0 } }
  canvas { layout 0 wall {}
    segment { channel "c" wall { bottom_left [ -1 -1 -2 ] bottom_right [ 1 -1 -2 ]
                                 top_left [ -1 1 -2 ] } } }
  compound { channel ( segment 0 view 0 ) } } })";
    const PlanTask& draw = plan(text).channels.at(0).tasks.at(1);
    EXPECT_DOUBLE_EQ(draw.frustum.left, -.05);  // 1 m at 2 m, seen at near .1
}

TEST(Destination, ViewWallOverridesTheSegmentAndCanvas) {
    const FramePlan p = plan(config_with(
        "layout { view { observer 0 wall { bottom_left [ -4 -1 -1 ] bottom_right [ 4 -1 -1 ] "
        "top_left [ -4 1 -1 ] } } }",
        "", "compound { channel ( segment 0 view 0 ) }"));
    // The view's wall spans the whole canvas; segment 0 shows its left half.
    EXPECT_DOUBLE_EQ(p.channels.at(0).tasks.at(1).frustum.left, -.4);
    EXPECT_DOUBLE_EQ(p.channels.at(0).tasks.at(1).frustum.right, 0);
}

TEST(Destination, OnlyTheCanvasesFirstLayoutIsPlanned) {
    const FramePlan p = plan(config_with(
        "layout { view { observer 0 } } layout { name \"other\" view { observer 0 } }", "layout 1",
        "compound { channel ( segment 0 layout 1 view 0 ) } "
        "compound { channel ( segment 0 layout 0 view 0 ) }"));
    // Layout 0 is active; the compound of layout 1 is inactive, and segment 1
    // gets an implicit compound.
    ASSERT_EQ(p.destinations.size(), 2u);
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) EXPECT_NE(task.compound, "0");
    }
}

TEST(Destination, StereoViewShowsLeftAndRightAndPassiveSegmentsOneEye) {
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 100 100 ] channel { name "l" } }
                   window { viewport [ 0 0 100 100 ] channel { name "r" } } } }
  observer {} layout { view { mode STEREO observer 0 } }
  canvas { layout 0 wall {}
    segment { channel "l" eye [ LEFT ] } segment { channel "r" eye [ RIGHT ] } }
  compound { channel ( segment 0 view 0 ) } compound { channel ( segment 1 view 0 ) } } })";
    const FramePlan p = plan(text);
    for (const PlanTask& task : p.channels.at(0).tasks) EXPECT_EQ(task.eye, Eye::left);
    for (const PlanTask& task : p.channels.at(1).tasks) EXPECT_EQ(task.eye, Eye::right);
}

TEST(Destination, ASegmentForEyesItsViewsModeDoesNotDrawShowsNothing) {
    // Equalizer's passive stereo: a third, cyclop segment for when the
    // view is MONO; while it is STEREO, its channel is idle.
    const std::string text = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 200 100 ]
    channel { name "l" viewport [ 0 0 .5 1 ] } channel { name "r" viewport [ .5 0 .5 1 ] }
    channel { name "mono" } } } }
  observer {} layout { view { mode STEREO observer 0 } }
  canvas { layout 0 wall {}
    segment { channel "l" eye [ LEFT ] } segment { channel "r" eye [ RIGHT ] }
    segment { channel "mono" eye [ CYCLOP ] } } } })";
    const FramePlan p = plan(text);
    ASSERT_EQ(p.destinations.size(), 2u);
    EXPECT_EQ(p.destinations[0].channel, "l");
    EXPECT_EQ(p.destinations[1].channel, "r");
    for (const ChannelPlan& c : p.channels) EXPECT_NE(c.channel, "mono");
}

TEST(Destination, ACompoundThatAsksForNoTaskOnlyJoinsItsBarrier) {
    // As Equalizer's issue155 config: `task [ ]` compounds that hold the
    // segments' channels in a swap barrier; the segments' own compounds
    // draw, their destinations numbered as if the others were not there.
    const FramePlan p =
        plan(config_with("layout { view { observer 0 } }", "",
                         R"(compound { compound { channel "left" task [ ] swapbarrier { name "b" } }
                      compound { channel "right" task [ ] swapbarrier { name "b" } } })"));
    ASSERT_EQ(p.destinations.size(), 2u);
    EXPECT_THAT(p.swap_barriers, ::testing::ElementsAre(::testing::ElementsAre("left", "right")));
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) {
            EXPECT_EQ(p.destinations.at(std::size_t(task.destination)).channel, c.channel);
        }
    }
}

TEST(Destination, ACompoundForAnotherModeOfItsViewShowsNothing) {
    // As Equalizer's passive powerwall: a CYCLOP compound for when the view
    // is MONO, beside the eye compounds that draw while it is STEREO.
    const FramePlan p = plan(config_with("layout { view { mode STEREO observer 0 } }", "", R"(
  compound { channel ( segment 0 view 0 ) eye [ CYCLOP ] }
  compound { channel ( segment 0 view 0 ) eye [ LEFT RIGHT ] })"));
    // Segment 0's stereo compound and segment 1's implicit one.
    ASSERT_EQ(p.destinations.size(), 2u);
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) EXPECT_NE(task.compound, "0");
    }
}

TEST(Destination, ADestinationThatPlansNoTaskIsAnError) {
    // It only assembles, and in odd frames its one source does not draw.
    const std::string text = config_with("layout { view { observer 0 } }", "", R"(
  compound { channel ( segment 0 view 0 ) task [ ASSEMBLE ]
    compound { channel "right" period 2 phase 0 outputframe { name "f" } }
    inputframe { name "f" } })");
    PlanRequest odd;
    odd.frame = 1;
    try {
        (void)plan_frame(parse_config(text, "d.eqc"), odd);
        FAIL() << "planned a destination that shows nothing";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("d.eqc:"));
        EXPECT_THAT(error.what(), HasSubstr("destination channel left plans no task in frame 1"));
    }
}

TEST(Destination, CanvasSwapBarrierJoinsAllItsSegments) {
    const FramePlan p = plan(config_with("layout { view { observer 0 } }", "swapbarrier {}",
                                         "compound { channel ( segment 0 view 0 ) } "
                                         "compound { channel ( segment 1 view 0 ) }"));
    ASSERT_EQ(p.swap_barriers.size(), 1u);
    EXPECT_THAT(p.swap_barriers[0], ::testing::ElementsAre("left", "right"));
}

TEST(Destination, ViewThatMissesTheSegmentIsAnError) {
    try {
        plan(config_with("layout { view { observer 0 viewport [ 0 0 .5 1 ] } }", "",
                         "compound { channel ( segment 1 view 0 ) }"));
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("does not overlap segment 1"));
    }
}

TEST(Destination, UnknownSegmentIsAnError) {
    try {
        plan(config_with("layout { view { observer 0 } }", "",
                         "compound { channel ( segment 7 view 0 ) }"));
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("unknown segment 7"));
    }
}

}  // namespace
}  // namespace tessera::core
