// DPlex (time multiplexing): a compound with `period P phase p` draws frame
// N where N % P == p, inherits both to its children, and has no task and
// joins no barrier in the other frames; the destination shows the frame
// of whichever compound drew it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "plan_tasks.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using plan_tasks::first;
using plan_tasks::kinds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using enum TaskKind;

// channel1 shows what channel2 and channel3 draw in turns, every window
// 640x480 on its own pipe.
std::string config_with(const std::string& compounds) {
    std::string pipes;
    for (int i = 1; i <= 3; ++i) {
        const std::string n = std::to_string(i);
        pipes +=
            "pipe { window { viewport [ 0 0 640 480 ] channel { name \"channel" + n + "\" } } }\n";
    }
    return "#Equalizer 1.1 ascii\nserver { config {\nappNode {\n" + pipes + "}\n" + compounds +
           "\n} }\n";
}

const std::string dplex = config_with(R"(compound { channel "channel1"
  framerate_equalizer {}
  compound { channel "channel2" phase 0 period 2 outputframe { name "frame.DPlex" } }
  compound { channel "channel3" phase 1 period 2 outputframe { name "frame.DPlex" } }
  inputframe { name "frame.DPlex" } })");

FramePlan plan(const std::string& text, std::uint64_t frame) {
    PlanRequest request;
    request.frame = frame;
    return plan_frame(parse_config(text, "dplex.eqc"), request);
}

const ChannelPlan* find(const FramePlan& plan, const std::string& name) {
    for (const ChannelPlan& c : plan.channels) {
        if (c.channel == name) return &c;
    }
    return nullptr;
}

TEST(DPlex, EachFrameIsDrawnByTheCompoundWhosePhaseItIs) {
    for (std::uint64_t frame = 0; frame < 5; ++frame) {
        SCOPED_TRACE("frame " + std::to_string(frame));
        const FramePlan p = plan(dplex, frame);
        const std::string drawing = frame % 2 == 0 ? "channel2" : "channel3";
        const std::string idle = frame % 2 == 0 ? "channel3" : "channel2";
        const ChannelPlan* source = find(p, drawing);
        ASSERT_NE(source, nullptr);
        EXPECT_THAT(kinds(*source), ElementsAre(clear, draw, readback));
        EXPECT_EQ(first(*source, readback).output_frame, "frame.DPlex");
        EXPECT_EQ(find(p, idle), nullptr) << idle << " has tasks in another's phase";

        const ChannelPlan* destination = find(p, "channel1");
        ASSERT_NE(destination, nullptr);
        // The destination draws nothing of its own: it clears and shows
        // the one frame drawn this time.
        EXPECT_THAT(kinds(*destination), ElementsAre(clear, assemble));
        const PlanTask& shown = first(*destination, assemble);
        ASSERT_EQ(shown.input_frames.size(), 1u);
        EXPECT_EQ(shown.input_frames[0].from_channel, drawing);
        EXPECT_EQ(shown.input_frames[0].destination_viewport, (PixelViewport{0, 0, 640, 480}));
    }
}

TEST(DPlex, EachPhaseDrawsTheWholeViewAsOneWindowWould) {
    const FramePlan one = plan(config_with(R"(compound { channel "channel1" })"), 0);
    const PlanTask& alone = first(one.channels.at(0), draw);
    for (std::uint64_t frame = 0; frame < 2; ++frame) {
        const FramePlan p = plan(dplex, frame);
        const PlanTask& drawn = first(*find(p, frame == 0 ? "channel2" : "channel3"), draw);
        EXPECT_EQ(drawn.frustum, alone.frustum);
        EXPECT_EQ(drawn.view_matrix, alone.view_matrix);
        EXPECT_EQ(drawn.destination_viewport, alone.destination_viewport);
    }
}

TEST(DPlex, ChildrenInheritThePeriodAndPhase) {
    // A sort-first split that draws every third frame, in phase 2.
    const std::string text = config_with(R"(compound { channel "channel1"
  compound { period 3 phase 2
    compound { channel "channel2" viewport [ 0 0 .5 1 ] outputframe { name "l" } }
    compound { channel "channel3" viewport [ .5 0 .5 1 ] outputframe { name "r" } } }
  inputframe { name "l" } inputframe { name "r" } })");
    for (std::uint64_t frame = 0; frame < 6; ++frame) {
        const FramePlan p = plan(text, frame);
        const bool drawn = frame % 3 == 2;
        EXPECT_EQ(find(p, "channel2") != nullptr, drawn) << "frame " << frame;
        EXPECT_EQ(find(p, "channel3") != nullptr, drawn) << "frame " << frame;
    }
}

TEST(DPlex, ACompoundDrawsOnlyInFramesItsParentDraws) {
    // The child says every frame; its parent only the even ones.
    const std::string text = config_with(R"(compound { channel "channel1"
  compound { channel "channel2" period 2 phase 0
    compound { period 1 phase 0 outputframe { name "f" } } }
  inputframe { name "f" } })");
    EXPECT_NE(find(plan(text, 0), "channel2"), nullptr);
    EXPECT_EQ(find(plan(text, 1), "channel2"), nullptr);
}

TEST(DPlex, OnlyTheCompoundsDrawingAFrameJoinItsSwapBarrier) {
    const std::string text = config_with(R"(compound { channel "channel1"
  compound { channel "channel2" phase 0 period 2 swapbarrier {} outputframe { name "d" } }
  compound { channel "channel3" phase 1 period 2 swapbarrier {} outputframe { name "d" } }
  inputframe { name "d" } })");
    EXPECT_THAT(plan(text, 0).swap_barriers, ElementsAre(ElementsAre("channel2")));
    EXPECT_THAT(plan(text, 1).swap_barriers, ElementsAre(ElementsAre("channel3")));
}

TEST(DPlex, ADestinationShowsEveryFrame) {
    const std::string text = config_with(R"(compound { channel "channel1" period 2 phase 1 })");
    try {
        (void)plan(text, 1);
        FAIL() << "planned a destination that shows every other frame";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("dplex.eqc:"));
        EXPECT_THAT(error.what(), HasSubstr("period 2 on a destination compound"));
    }
}

TEST(DPlex, APhaseOutsideItsPeriodIsAnError) {
    const std::string text = config_with(R"(compound { channel "channel1"
  compound { channel "channel2" period 2 phase 2 outputframe { name "d" } }
  inputframe { name "d" } })");
    try {
        (void)plan(text, 0);
        FAIL() << "planned phase 2 of period 2";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("period 2 phase 2: expected"));
    }
}

}  // namespace
}  // namespace tessera::core
