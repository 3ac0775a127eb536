// The framerate equalizer's control law: a DPlex destination shows frames
// no faster than its children's average time per frame (a child's busy time
// over its period) allows, with Equalizer's 5 % margin, averaged over one
// full turn of the longest period.
#include "tessera/core/framerate_equalizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

// channel1 shows what channel2 and channel3 draw in turns.
const std::string dplex = R"(#Equalizer 1.1 ascii
server { config {
  appNode {
    pipe { window { viewport [ 0 0 64 48 ] channel { name "channel1" } } }
    pipe { window { viewport [ 0 0 64 48 ] channel { name "channel2" } } }
    pipe { window { viewport [ 0 0 64 48 ] channel { name "channel3" } } } }
  compound { channel "channel1"
    framerate_equalizer {}
    compound { channel "channel2" phase 0 period 2 outputframe { name "d" } }
    compound { channel "channel3" phase 1 period 2 outputframe { name "d" } }
    inputframe { name "d" } } } })";

const Config& config() {
    static const ConfigFile file = parse_config(dplex, "dplex.eqc");
    return file.configs.front();
}

FramePlan plan(std::uint64_t frame) {
    PlanRequest request;
    request.frame = frame;
    return plan_frame(config(), request);
}

// Every task of `channel` in `plan` timed `seconds` in all.
std::vector<TaskTime> timed(const FramePlan& plan, const std::string& channel, double seconds) {
    std::vector<TaskTime> times;
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        if (plan.channels[c].channel != channel) continue;
        const auto& tasks = plan.channels[c].tasks;
        for (std::size_t t = 0; t < tasks.size(); ++t) {
            times.push_back({c, t, seconds / double(tasks.size())});
        }
    }
    return times;
}

// The phase's drawing channel, timed.
std::vector<TaskTime> source(const FramePlan& plan, double seconds) {
    return timed(plan, plan.frame % 2 == 0 ? "channel2" : "channel3", seconds);
}

FramerateEqualizer equalizer() { return FramerateEqualizer(framerate_compounds(config()).at(0)); }

TEST(FramerateEqualizer, FindsItsCompoundAndTheChildrensPeriods) {
    const auto found = framerate_compounds(config());
    ASSERT_EQ(found.size(), 1u);
    EXPECT_EQ(found[0].path, "0");
    ASSERT_EQ(found[0].children.size(), 2u);
    EXPECT_EQ(found[0].children[0].path, "0/0");
    EXPECT_EQ(found[0].children[0].period, 2);
    EXPECT_EQ(found[0].children[1].path, "0/1");
    EXPECT_EQ(found[0].children[1].period, 2);
}

TEST(FramerateEqualizer, ChildrenInheritTheirAncestorsPeriod) {
    const ConfigFile file = parse_config(R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 64 48 ] channel { name "channel1" } } } }
  compound { channel "channel1"
    compound { period 3 phase 0
      compound { framerate_equalizer {} compound { } compound { period 1 } } } } } })",
                                         "inherit.eqc");
    const auto found = framerate_compounds(file.configs.front());
    ASSERT_EQ(found.size(), 1u);
    EXPECT_EQ(found[0].path, "0/0/0");
    ASSERT_EQ(found[0].children.size(), 2u);
    EXPECT_EQ(found[0].children[0].period, 3);
    EXPECT_EQ(found[0].children[1].period, 1);
}

TEST(FramerateEqualizer, NoRateBeforeAFrameIsMeasured) {
    EXPECT_EQ(equalizer().max_rate(), std::nullopt);
}

TEST(FramerateEqualizer, AChildsTimeCountsOverItsPeriod) {
    FramerateEqualizer e = equalizer();
    const FramePlan p = plan(0);
    // 24 ms for a frame that is one of two in turn: 12 ms a frame.
    e.measure(p, source(p, .024));
    ASSERT_TRUE(e.max_rate());
    EXPECT_NEAR(*e.max_rate(), 1 / (.012 * framerate_slowdown), 1e-9);
}

TEST(FramerateEqualizer, AveragesTheNewestTurn) {
    FramerateEqualizer e = equalizer();
    for (std::uint64_t frame = 0; frame < 3; ++frame) {
        const FramePlan p = plan(frame);
        e.measure(p, source(p, .02 * double(frame + 1)));
    }
    // Period 2: frames 1 and 2 are kept, 20 and 30 ms a frame.
    EXPECT_NEAR(*e.max_rate(), 1 / (.025 * framerate_slowdown), 1e-9);
}

TEST(FramerateEqualizer, FramesFinishingOutOfOrderKeepTheNewest) {
    FramerateEqualizer e = equalizer();
    const FramePlan p3 = plan(3);
    const FramePlan p2 = plan(2);
    const FramePlan p0 = plan(0);
    e.measure(p3, source(p3, .04));
    e.measure(p2, source(p2, .08));
    // Older than both frames kept: no news.
    e.measure(p0, source(p0, 1));
    EXPECT_NEAR(*e.max_rate(), 1 / (.03 * framerate_slowdown), 1e-9);
}

TEST(FramerateEqualizer, OnlyTheChildrensChannelsCount) {
    FramerateEqualizer e = equalizer();
    const FramePlan p = plan(0);
    // The destination's own assembling is no child's.
    e.measure(p, timed(p, "channel1", .5));
    EXPECT_EQ(e.max_rate(), std::nullopt);
    e.measure(p, source(p, .02));
    EXPECT_NEAR(*e.max_rate(), 1 / (.01 * framerate_slowdown), 1e-9);
}

TEST(FramerateEqualizer, RefusesTimesThatDoNotFitThePlan) {
    FramerateEqualizer e = equalizer();
    const FramePlan p = plan(0);
    const std::vector<TaskTime> beyond{{p.channels.size(), 0, .01}};
    EXPECT_THROW(e.measure(p, beyond), std::invalid_argument);
    auto negative = source(p, .01);
    negative.front().time = -1;
    EXPECT_THROW(e.measure(p, negative), std::invalid_argument);
    auto nan = source(p, .01);
    nan.front().time = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(e.measure(p, nan), std::invalid_argument);
    EXPECT_EQ(e.max_rate(), std::nullopt);
}

}  // namespace
}  // namespace tessera::core
