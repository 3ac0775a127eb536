// The `compositing` attribute (compositing.cpp), every schedule seen through
// the plans it gives: every input frame has one producer, every destination
// pixel composites every data range once and gets one finished tile, and
// each round sends all but one part of what a child holds.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "compositing_plans.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using namespace compositing_plans;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

struct Children {
    const char* compositing;  // the attribute's value
    int n;
    bool destination_draws;
};

void PrintTo(const Children& children, std::ostream* out) {
    *out << "compositing " << children.compositing << ", " << children.n
         << " children, destination " << (children.destination_draws ? "draws" : "composites");
}

class Schedules : public ::testing::TestWithParam<Children> {
protected:
    int n() const { return GetParam().n; }
    bool destination_draws() const { return GetParam().destination_draws; }
    FramePlan planned() const {
        return plan(shorthand(GetParam().compositing, n(), destination_draws()), odd_window);
    }
    // The children that take part in the rounds: binary swap folds the
    // children beyond a power of two first.
    std::set<std::string> active_channels(const FramePlan& p) const {
        std::set<std::string> channels;
        for (int child = 0; child < n(); ++child) {
            const std::string channel = channel_of_child(child, destination_draws());
            if (!tasks_of(p, channel, TaskKind::assemble).empty() || n() == 1) {
                channels.insert(channel);
            }
        }
        return channels;
    }
};

TEST_P(Schedules, EveryInputFrameHasOneProducer) { expect_one_producer_per_input(planned()); }

TEST_P(Schedules, EveryDestinationPixelCompositesEveryRangeOnce) {
    expect_every_range_once(planned());
}

TEST_P(Schedules, EveryDestinationPixelGetsOneFinishedTile) {
    const FramePlan p = planned();
    const PixelViewport& d = p.destinations.at(0).size;
    std::vector<int> tiles(static_cast<std::size_t>(d.w * d.h));
    std::set<std::string> senders;
    for (const PlanTask* task : tasks_of(p, "channel1", TaskKind::assemble)) {
        for (const FrameInput& input : task->input_frames) {
            if (input.op != CompositeOp::tile) continue;
            EXPECT_TRUE(senders.insert(input.from_channel).second) << input.from_channel;
            const PixelViewport& r = input.destination_viewport;
            for (int y = r.y; y < r.y + r.h; ++y) {
                for (int x = r.x; x < r.x + r.w; ++x)
                    ++tiles[static_cast<std::size_t>(y * d.w + x)];
            }
        }
    }
    // A destination that draws keeps its own finished tile in place.
    const std::size_t kept = destination_draws() ? 1 : 0;
    EXPECT_EQ(senders.size(), active_channels(p).size() - kept);
    EXPECT_EQ(std::count_if(tiles.begin(), tiles.end(), [](int t) { return t > 1; }), 0);
    // What no tile covers is the band the destination holds: whole rows, one run of them.
    std::vector<int> open_rows;
    for (int y = 0; y < d.h; ++y) {
        const auto row = tiles.begin() + y * d.w;
        const auto uncovered = std::count(row, row + d.w, 0);
        if (uncovered == 0) continue;
        EXPECT_EQ(uncovered, d.w) << "row " << y;
        open_rows.push_back(y);
    }
    if (destination_draws()) {
        ASSERT_FALSE(open_rows.empty());
        EXPECT_EQ(open_rows.back() - open_rows.front() + 1, static_cast<int>(open_rows.size()));
    } else {
        EXPECT_TRUE(open_rows.empty());
    }
}

// A round's readbacks come between two assembles: k - 1 parts of the band
// the child holds, whole rows each and as near a k-th of it as rows allow;
// the child keeps the one run of rows left, and the group sizes of the
// rounds multiply to the number of children taking part.
TEST_P(Schedules, EachRoundSendsAllButOnePartOfTheBandTheChildHolds) {
    const FramePlan p = planned();
    const PixelViewport whole = p.destinations.at(0).size;
    const std::set<std::string> active = active_channels(p);
    for (const std::string& channel : active) {
        SCOPED_TRACE(channel);
        std::vector<std::vector<PixelViewport>> rounds(1);
        for (const ChannelPlan& c : p.channels) {
            if (c.channel != channel) continue;
            for (const PlanTask& task : c.tasks) {
                if (task.kind == TaskKind::assemble && !rounds.back().empty())
                    rounds.emplace_back();
                if (task.kind != TaskKind::readback || task.buffers == BufferMask(Buffer::color))
                    continue;
                EXPECT_TRUE(task.buffers.has(Buffer::depth));
                rounds.back().push_back(task.destination_viewport);
            }
        }
        if (rounds.back().empty()) rounds.pop_back();
        PixelViewport held = whole;
        std::size_t product = 1;
        for (std::vector<PixelViewport>& parts : rounds) {
            const int k = static_cast<int>(parts.size()) + 1;
            product *= static_cast<std::size_t>(k);
            std::vector<bool> taken(static_cast<std::size_t>(held.h));
            for (const PixelViewport& part : parts) {
                EXPECT_EQ(part.x, held.x);
                EXPECT_EQ(part.w, held.w);
                // Split edges round to rows: a part is a k-th within one row.
                EXPECT_LE(std::abs(k * part.h - held.h), k) << part.h << " of " << held.h;
                for (int y = part.y; y < part.y + part.h; ++y) {
                    ASSERT_GE(y, held.y);
                    ASSERT_LT(y, held.y + held.h);
                    EXPECT_FALSE(taken[std::size_t(y - held.y)]) << "row " << y << " sent twice";
                    taken[std::size_t(y - held.y)] = true;
                }
            }
            const auto first = std::find(taken.begin(), taken.end(), false);
            ASSERT_NE(first, taken.end()) << "nothing kept";
            const auto end = std::find(first, taken.end(), true);
            EXPECT_EQ(std::find(end, taken.end(), false), taken.end()) << "kept rows split";
            held = {held.x, held.y + int(first - taken.begin()), held.w, int(end - first)};
        }
        EXPECT_EQ(product, active.size());
        // The finished tile is what the last round kept.
        for (const PlanTask* readback : tasks_of(p, channel, TaskKind::readback)) {
            if (readback->buffers == BufferMask(Buffer::color)) {
                EXPECT_EQ(readback->destination_viewport, held);
            }
        }
    }
}

std::string name_children(const ::testing::TestParamInfo<Children>& info) {
    std::string name = info.param.compositing;
    name.erase(
        std::remove_if(name.begin(), name.end(), [](char c) { return c == '_' || c == ' '; }),
        name.end());
    return name + std::to_string(info.param.n) +
           (info.param.destination_draws ? "DestinationDraws" : "DestinationComposites");
}

std::vector<Children> every_schedule() {
    std::vector<Children> out;
    for (const char* compositing :
         {"direct_send", "binary_swap", "radix_k", "radix_k 2", "radix_k 3"}) {
        for (const int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 12}) {
            out.push_back({compositing, n, true});
            out.push_back({compositing, n, false});
        }
    }
    return out;
}

INSTANTIATE_TEST_SUITE_P(Counts, Schedules, ::testing::ValuesIn(every_schedule()), name_children);

// ---- what each schedule's rounds are ----------------------------------------

// Readbacks of depth parts per round on the channel of `child`.
std::vector<std::size_t> parts_per_round(const FramePlan& p, const std::string& channel) {
    std::vector<std::size_t> out(1);
    for (const ChannelPlan& c : p.channels) {
        if (c.channel != channel) continue;
        for (const PlanTask& task : c.tasks) {
            if (task.kind == TaskKind::assemble && out.back() != 0) out.push_back(0);
            if (task.kind == TaskKind::readback && task.buffers.has(Buffer::depth)) ++out.back();
        }
    }
    if (out.back() == 0) out.pop_back();
    return out;
}

TEST(Compositing, DirectSendIsOneRoundToEveryOtherChild) {
    EXPECT_THAT(parts_per_round(plan(shorthand("direct_send", 6), odd_window), "channel2"),
                ElementsAre(5u));
}

TEST(Compositing, BinarySwapSendsOneHalfPerRound) {
    EXPECT_THAT(parts_per_round(plan(shorthand("binary_swap", 8), odd_window), "channel2"),
                ElementsAre(1u, 1u, 1u));
}

TEST(Compositing, RadixKGroupsByTheFactorsNearestK) {
    // With k = 3, 12 = 3 x 2 x 2: after the 3, the divisor of 4 nearest 3
    // is 2. IceT's default k = 8 takes 12 = 6 x 2.
    EXPECT_THAT(parts_per_round(plan(shorthand("radix_k 3", 12), odd_window), "channel2"),
                ElementsAre(2u, 1u, 1u));
    EXPECT_THAT(parts_per_round(plan(shorthand("radix_k", 12), odd_window), "channel2"),
                ElementsAre(5u, 1u));
}

// ---- one child, paths, nesting, ranges, refusals ----------------------------

TEST(Compositing, OneChildOnTheDestinationIsAPlainCompound) {
    const std::string plain = resources(1) +
                              "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n"
                              "compound { range [ 0 1 ] } } } }\n";
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k"}) {
        SCOPED_TRACE(compositing);
        expect_same_tasks(plan(shorthand(compositing, 1), odd_window), plan(plain, odd_window),
                          FrameNames::ignored);
    }
}

TEST(Compositing, LoadEqualizedRangesCompositeAsWrittenOnes) {
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k 2"}) {
        SCOPED_TRACE(compositing);
        const std::string equalized = resources(4) + R"(
            compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]
                load_equalizer { mode DB } compositing )" +
                                      compositing + R"(
                compound {} compound { channel "channel2" }
                compound { channel "channel3" } compound { channel "channel4" } } } })";
        const std::string written = resources(4) + R"(
            compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing )" +
                                    compositing + R"(
                compound { range [ 0 .1 ] } compound { channel "channel2" range [ .1 .5 ] }
                compound { channel "channel3" range [ .5 .6 ] }
                compound { channel "channel4" range [ .6 1 ] } } } })";
        PlanRequest request;
        request.window = odd_window;
        request.splits["0"].ranges = {{0, .1}, {.1, .5}, {.5, .6}, {.6, 1}};
        const FramePlan p = plan_frame(parse_config(equalized, "lb.eqc"), request);
        expect_same_tasks(p, plan(written, odd_window), FrameNames::ignored);
        expect_every_range_once(p);
    }
}

TEST(Compositing, TasksKeepTheConfigsCompoundPaths) {
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k"}) {
        std::set<std::string> paths;
        for (const ChannelPlan& c : plan(shorthand(compositing, 3), odd_window).channels) {
            for (const PlanTask& task : c.tasks) paths.insert(task.compound);
        }
        EXPECT_THAT(paths, ElementsAre("0", "0/0", "0/1", "0/2")) << compositing;
    }
}

TEST(Compositing, BinarySwapNestedInADirectSendChildRoutesEveryRangeOnce) {
    const std::string text = resources(4) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing direct_send
            compound { range [ 0 .5 ] }
            compound { channel "channel2" range [ .5 1 ] compositing binary_swap
                compound { range [ 0 .25 ] }
                compound { channel "channel3" range [ .25 .5 ] }
                compound { channel "channel4" range [ .5 1 ] } } } } })";
    const FramePlan p = plan(text, odd_window);
    expect_one_producer_per_input(p);
    expect_every_range_once(p);
    std::set<std::string> paths;
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) paths.insert(task.compound);
    }
    EXPECT_THAT(paths, ElementsAre("0", "0/0", "0/1", "0/1/0", "0/1/1", "0/1/2"));
}

TEST(Compositing, RadixKNestedInABinarySwapChildRoutesEveryRangeOnce) {
    const std::string text = resources(5) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing binary_swap
            compound { range [ 0 .5 ] }
            compound { channel "channel2" range [ .5 1 ] compositing radix_k 2
                compound { range [ 0 .5 ] }
                compound { channel "channel3" range [ .5 .75 ] }
                compound { channel "channel4" range [ .75 .9 ] }
                compound { channel "channel5" range [ .9 1 ] } } } } })";
    const FramePlan p = plan(text, odd_window);
    expect_one_producer_per_input(p);
    expect_every_range_once(p);
}

TEST(Compositing, ColorOnlyFramesBlend) {
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k 2"}) {
        std::string text = shorthand(compositing, 5);
        text.replace(text.find("buffer [ COLOR DEPTH ]"), 22, "buffer [ COLOR ]");
        const FramePlan p = plan(text, odd_window);
        std::set<CompositeOp> ops;
        for (const ChannelPlan& c : p.channels) {
            for (const PlanTask& task : c.tasks) {
                for (const FrameInput& input : task.input_frames) ops.insert(input.op);
            }
        }
        EXPECT_THAT(ops, ElementsAre(CompositeOp::tile, CompositeOp::alpha)) << compositing;
        expect_every_range_once(p);
    }
}

void expect_refused(const std::string& text, const std::string& why) {
    try {
        plan(text);
        FAIL() << "expected a ConfigError: " << why;
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr(why));
    }
}

TEST(Compositing, NoChildrenIsRefusedInTheSchedulesWords) {
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k"}) {
        expect_refused(resources(1) + "compound { channel ( segment 0 view 0 ) compositing " +
                           compositing + " } } }",
                       std::string(compositing) + " needs child compounds");
    }
}

TEST(Compositing, TwoChildrenOnOneChannelAreRefused) {
    for (const char* compositing : {"direct_send", "binary_swap", "radix_k"}) {
        expect_refused(resources(2) + "compound { channel ( segment 0 view 0 ) compositing " +
                           compositing + R"(
                                compound { channel "channel2" range [ 0 .5 ] }
                                compound { channel "channel2" range [ .5 1 ] } } } })",
                       "children 0 and 1 share one");
    }
}

TEST(Compositing, ViewportOnAChildIsUnsupported) {
    const std::string text = resources(2) +
                             R"(compound { channel ( segment 0 view 0 ) compositing radix_k
                                compound { range [ 0 .5 ] }
                                compound { channel "channel2" viewport [ 0 0 .5 1 ]
                                           range [ .5 1 ] } } } })";
    try {
        plan(text);
        FAIL() << "expected UnsupportedError";
    } catch (const UnsupportedError& error) {
        EXPECT_EQ(error.attribute(), "viewport on a child of compositing radix_k");
    }
}

TEST(Compositing, RadixKOfOneIsRefusedWhereItIsWritten) {
    try {
        (void)parse_config(shorthand("radix_k 1", 2), "k.eqc");
        FAIL() << "expected a ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), HasSubstr("a group size of 2 or more"));
        EXPECT_THAT(error.what(), HasSubstr("k.eqc:"));
    }
}

}  // namespace
}  // namespace tessera::core

namespace tessera::core {
namespace {

// The order of the one input of channel2's direct-send assemble, which
// blends channel1's slab [0 0.5] with channel2's own [0.5 1], seen from
// `eye` on the data axis.
int order_of_received_slab(double eye) {
    const std::string text = compositing_plans::resources(2) +
                             "compound { channel ( segment 0 view 0 ) buffer [ COLOR ]\n"
                             "compositing direct_send\n"
                             "compound { range [ 0 0.5 ] }\n"
                             "compound { channel \"channel2\" range [ 0.5 1 ] }\n"
                             "} } }\n";
    PlanRequest request;
    request.camera = Camera{{0, 0, eye}, {0, 0, 0}, {0, 1, 0}};
    const FramePlan plan = plan_frame(parse_config(text, "alpha.eqc"), request);
    for (const ChannelPlan& channel : plan.channels) {
        if (channel.channel != "channel2") continue;
        for (const PlanTask& task : channel.tasks) {
            if (task.kind != TaskKind::assemble) continue;
            EXPECT_EQ(task.input_frames.size(), 1u);
            EXPECT_EQ(task.input_frames.front().op, CompositeOp::alpha);
            return task.input_frames.front().order;
        }
    }
    ADD_FAILURE() << "channel2 has no assemble";
    return -1;
}

// A channel's own slab goes back to front among the slabs it receives:
// the plan leaves its order free, the lowest no input takes.
TEST(Compositing, AChannelsOwnSlabKeepsItsPlaceInTheBackToFrontOrder) {
    // From +z, channel1's slab [0 0.5] is the farther one: received first
    // (order 0), the own nearer slab then takes order 1.
    EXPECT_EQ(order_of_received_slab(2.2), 0);
    // From -z it is the nearer one: the own slab takes order 0.
    EXPECT_EQ(order_of_received_slab(-2.2), 1);
}

}  // namespace
}  // namespace tessera::core
