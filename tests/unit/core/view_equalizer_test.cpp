// The view equalizer: the pipes of a wall's segments shared by load, as
// Equalizer's law shares them; the usage it decides takes leaves out of a
// frame or weights them in their segment's load equalizer; and the frame
// loop of both equalizers together evens out the pipes of an unbalanced
// wall.
#include "tessera/core/view_equalizer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "equalizer_corpus.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/load_equalizer.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::ElementsAre;

// Equalizer's 2-window.wall.lb: two segments, each on its own pipe, each
// helped by the other's pipe (channel "channel2" draws part of segment 0,
// "channel1" part of segment 1), each segment with its load equalizer.
const std::string wall = R"(#Equalizer 1.1 ascii
server { config {
  appNode {
    pipe { name "GPU 1" window { viewport [ 0 0 320 200 ] channel { name "channel1" } } }
    pipe { name "GPU 2" window { viewport [ 0 0 320 200 ] channel { name "channel2" } } } }
  observer {}
  layout { view { observer 0 } }
  canvas { layout 0 wall {}
    segment { channel "channel1" viewport [ 0 0 .5 1 ] }
    segment { channel "channel2" viewport [ .5 0 .5 1 ] } }
  compound { view_equalizer {}
    compound { channel ( segment 0 view 0 ) load_equalizer {}
      compound {}
      compound { channel "channel2" outputframe {} }
      inputframe { name "frame.channel2" } }
    compound { channel ( segment 1 view 0 ) load_equalizer {}
      compound {}
      compound { channel "channel1" outputframe {} }
      inputframe { name "frame.channel1" } } } } }
)";

const Config& wall_config() {
    static const ConfigFile file = parse_config(wall, "wall.eqc");
    return file.configs.front();
}

FramePlan plan(const std::map<std::string, double>& usage,
               const std::map<std::string, EqualizerSplit>& splits = {}) {
    PlanRequest request;
    request.usage = usage;
    request.splits = splits;
    return plan_frame(wall_config(), request);
}

// Per segment, a draw costs its pixels times the segment's density: the
// left segment three times the right one.
double draw_cost(const FramePlan& plan, const PlanTask& task) {
    const double density =
        plan.destinations[std::size_t(task.destination)].channel == "channel1" ? 3.0 : 1.0;
    return density * task.pixel_viewport.w * task.pixel_viewport.h * 1e-6;
}

std::vector<TaskTime> times_of(const FramePlan& plan) {
    std::vector<TaskTime> times;
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        for (std::size_t t = 0; t < plan.channels[c].tasks.size(); ++t) {
            const PlanTask& task = plan.channels[c].tasks[t];
            times.push_back({c, t, task.kind == TaskKind::draw ? draw_cost(plan, task) : 0.0});
        }
    }
    return times;
}

// Each pipe's time in a frame: its channels draw one after the other.
std::map<std::string, double> pipe_times(const FramePlan& plan) {
    std::map<std::string, double> out;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            if (task.kind == TaskKind::draw) out[channel.pipe] += draw_cost(plan, task);
        }
    }
    return out;
}

TEST(ViewEqualizer, FindsTheViewsAndTheirLeaves) {
    const auto found = view_compounds(wall_config());
    ASSERT_EQ(found.size(), 1u);
    EXPECT_EQ(found[0].path, "0");
    EXPECT_THAT(found[0].leaves,
                ElementsAre(ElementsAre("0/0/0", "0/0/1"), ElementsAre("0/1/0", "0/1/1")));
}

TEST(ViewEqualizer, UsesEveryLeafWholeUntilItHasMeasured) {
    ViewEqualizer equalizer(view_compounds(wall_config()).front());
    EXPECT_TRUE(equalizer.usage().empty());
}

// Equal loads: each segment has its own pipe's worth, so each draws on its
// own pipe alone.
TEST(ViewEqualizer, EqualViewsKeepToTheirOwnPipes) {
    ViewEqualizer equalizer(view_compounds(wall_config()).front());
    const FramePlan p = plan({});
    std::vector<TaskTime> times;
    for (std::size_t c = 0; c < p.channels.size(); ++c) {
        for (std::size_t t = 0; t < p.channels[c].tasks.size(); ++t) times.push_back({c, t, .01});
    }
    equalizer.measure(p, times);
    EXPECT_EQ(equalizer.usage(), (std::map<std::string, double>{
                                     {"0/0/0", 1}, {"0/0/1", 0}, {"0/1/0", 1}, {"0/1/1", 0}}));
}

// Loads 3:1 on two pipes: the left view needs 1.5 pipes, the right 0.5.
// The left takes its own pipe whole and the half of the right one that
// the right view leaves; the right view keeps to half its own pipe.
TEST(ViewEqualizer, AHeavierViewTakesWhatTheLighterLeavesOfItsPipe) {
    ViewEqualizer equalizer(view_compounds(wall_config()).front());
    const FramePlan p = plan({});
    std::vector<TaskTime> times;
    for (std::size_t c = 0; c < p.channels.size(); ++c) {
        for (std::size_t t = 0; t < p.channels[c].tasks.size(); ++t) {
            const PlanTask& task = p.channels[c].tasks[t];
            const bool left = compound_within(task.compound, "0/0");
            times.push_back({c, t, task.kind == TaskKind::draw ? (left ? .03 : .01) : 0.0});
        }
    }
    equalizer.measure(p, times);
    const auto& usage = equalizer.usage();
    EXPECT_DOUBLE_EQ(usage.at("0/0/0"), 1);
    EXPECT_DOUBLE_EQ(usage.at("0/0/1"), .5);
    EXPECT_DOUBLE_EQ(usage.at("0/1/0"), .5);
    EXPECT_DOUBLE_EQ(usage.at("0/1/1"), 0);
}

// A draw kept from the frame before has no time: the frame says nothing
// of the views' loads, and the usage stays.
TEST(ViewEqualizer, AFrameWithAnUntimedDrawLeavesTheUsage) {
    ViewEqualizer equalizer(view_compounds(wall_config()).front());
    const FramePlan p = plan({});
    std::vector<TaskTime> times;
    bool left_out = false;
    for (std::size_t c = 0; c < p.channels.size(); ++c) {
        for (std::size_t t = 0; t < p.channels[c].tasks.size(); ++t) {
            if (!left_out && p.channels[c].tasks[t].kind == TaskKind::draw) {
                left_out = true;
                continue;
            }
            times.push_back({c, t, .01});
        }
    }
    equalizer.measure(p, times);
    EXPECT_TRUE(equalizer.usage().empty());
}

// A leaf of usage 0 has no task, the frame it sent is no input any more,
// and its segment's split is of the one leaf left, the whole segment.
TEST(ViewEqualizer, ALeafOfUsageZeroTakesNoPartInTheFrame) {
    const FramePlan p = plan({{"0/1/1", 0}});
    for (const ChannelPlan& channel : p.channels) {
        for (const PlanTask& task : channel.tasks) {
            EXPECT_FALSE(compound_within(task.compound, "0/1/1")) << channel.channel;
            for (const FrameInput& in : task.input_frames) {
                EXPECT_NE(in.name, "frame.channel1") << "an input from the leaf taken out";
            }
            if (task.kind == TaskKind::draw && compound_within(task.compound, "0/1")) {
                EXPECT_EQ(task.destination_viewport.w, 320) << "the whole right segment";
            }
        }
    }
}

// A split made while both leaves drew gives way to the even split of the
// one left; it is an error only where it does not fit the children used.
TEST(ViewEqualizer, ASplitForOtherChildrenGivesWayToTheEvenSplit) {
    EqualizerSplit both;
    both.viewports = {{0, 0, .3, 1}, {.3, 0, .7, 1}};
    EXPECT_NO_THROW(plan({{"0/1/1", 0}}, {{"0/1", both}}));
    EXPECT_THROW(plan({}, {{"0/1", EqualizerSplit{{{0, 0, 1, 1}}, {}}}}), std::invalid_argument);
}

TEST(ViewEqualizer, UsageOutsideZeroToOneIsRefused) {
    EXPECT_THROW(plan({{"0/0/1", 1.5}}), std::invalid_argument);
    EXPECT_THROW(plan({{"0/0/1", -0.1}}), std::invalid_argument);
    EXPECT_THROW(plan({{"0/0/1", std::nan("")}}), std::invalid_argument);
}

// The frame loop of both equalizers on the 3:1 wall. At first every leaf
// draws half its segment: four draws. Then the light segment keeps to its
// own pipe (three draws a frame, one task and its transfer fewer), the
// heavy one takes its own pipe whole and, of the other, what Equalizer's
// law gives it: loads 0.192 (two leaves, 0.192 / 2 * sqrt 2 = 0.136) and
// 0.064 s over two pipes make 1.359 and 0.641 pipes, so 1 - 0.641 = 0.359
// of the second pipe. The heavy segment's load equalizer splits its work
// between its leaves in that proportion, to a pixel of its 320 columns.
TEST(ViewEqualizer, TheFrameLoopSharesTheWallsPipesByLoad) {
    std::vector<ViewEqualizer> views = view_equalizers(wall_config());
    std::map<std::string, EqualizerSplit> splits;
    LoadHistory history;
    std::map<std::string, double> usage;
    FramePlan first;
    FramePlan last;
    for (std::uint64_t frame = 0; frame < 30; ++frame) {
        PlanRequest request;
        request.frame = frame;
        request.splits = splits;
        request.usage = usage;
        const FramePlan p = plan_frame(wall_config(), request);
        const auto times = times_of(p);
        auto equalized = equalize_splits(wall_config(), p, times, splits, history, usage);
        EXPECT_TRUE(equalized.ignored.empty())
            << "frame " << frame << ": " << equalized.ignored.front();
        splits = std::move(equalized.splits);
        history = std::move(equalized.history);
        for (ViewEqualizer& view : views) view.measure(p, times);
        usage = usage_of(views);
        (frame == 0 ? first : last) = p;
    }
    const auto draws = [](const FramePlan& p) {
        int n = 0;
        for (const ChannelPlan& c : p.channels) {
            for (const PlanTask& t : c.tasks) n += t.kind == TaskKind::draw;
        }
        return n;
    };
    EXPECT_EQ(draws(first), 4);
    EXPECT_EQ(draws(last), 3);
    EXPECT_DOUBLE_EQ(usage.at("0/0/0"), 1);
    const double heavy = .192 / 2 * std::sqrt(2.);
    const double light = .064;
    const double light_pipes = light / ((heavy + light) / 2);
    EXPECT_NEAR(usage.at("0/0/1"), 1 - light_pipes, 1e-9);
    EXPECT_EQ(usage.at("0/1/1"), 0);
    double own = 0;
    double helper = 0;
    for (const ChannelPlan& c : last.channels) {
        for (const PlanTask& t : c.tasks) {
            if (t.kind != TaskKind::draw) continue;
            if (compound_within(t.compound, "0/0/0")) own += draw_cost(last, t);
            if (compound_within(t.compound, "0/0/1")) helper += draw_cost(last, t);
        }
    }
    // A pixel column of the segment is 1/320 of its work.
    EXPECT_NEAR(helper / (own + helper), usage.at("0/0/1") / (1 + usage.at("0/0/1")), 1. / 320);
}

// Every corpus config with a view equalizer through 12 frames of the loop,
// each draw costing its pixels (the first destination's three times as
// much, so that the views differ): every frame plans, every destination
// keeps a draw, and a usage is decided wherever the views are shown (two
// of them equalize a layout their canvas does not show first).
TEST(ViewEqualizer, EveryCorpusConfigWithOneRunsTheFrameLoop) {
    const auto corpus = support::equalizer_corpus();
    if (!std::filesystem::exists(corpus)) GTEST_SKIP() << "no corpus at " << corpus;
    int configs = 0;
    for (const auto& path : support::eqc_files(corpus)) {
        std::ifstream in(path);
        std::stringstream text;
        text << in.rdbuf();
        if (text.str().find("view_equalizer") == std::string::npos) continue;
        SCOPED_TRACE(path.filename().string());
        const ConfigFile file = parse_config(text.str(), path.filename().string());
        const Config& config = file.configs.front();
        try {
            plan_frame(config, {});
        } catch (const UnsupportedError&) {
            continue;  // it uses what the planner does not do yet besides
        }
        ++configs;
        std::vector<ViewEqualizer> views = view_equalizers(config);
        ASSERT_FALSE(views.empty());
        std::map<std::string, EqualizerSplit> splits;
        LoadHistory history;
        std::map<std::string, double> usage;
        // Whether the view equalizer's views are shown: a layout that is
        // not its canvas's active one has no task.
        bool shown = false;
        for (std::uint64_t frame = 0; frame < 12; ++frame) {
            PlanRequest request;
            request.frame = frame;
            request.splits = splits;
            request.usage = usage;
            FramePlan p;
            ASSERT_NO_THROW(p = plan_frame(config, request)) << "frame " << frame;
            std::vector<bool> drawn(p.destinations.size(), false);
            std::vector<TaskTime> times;
            for (std::size_t c = 0; c < p.channels.size(); ++c) {
                for (std::size_t t = 0; t < p.channels[c].tasks.size(); ++t) {
                    const PlanTask& task = p.channels[c].tasks[t];
                    double cost = 0;
                    if (task.kind == TaskKind::draw) {
                        drawn[std::size_t(task.destination)] = true;
                        cost = (task.destination == 0 ? 3e-6 : 1e-6) * task.pixel_viewport.w *
                               task.pixel_viewport.h;
                    }
                    times.push_back({c, t, cost});
                }
            }
            for (const ChannelPlan& c : p.channels) {
                for (const PlanTask& t : c.tasks) {
                    for (const ViewEqualizer& view : views) {
                        shown = shown || compound_within(t.compound, view.compound().path);
                    }
                }
            }
            for (std::size_t d = 0; d < drawn.size(); ++d) {
                EXPECT_TRUE(drawn[d]) << "frame " << frame << ": destination "
                                      << p.destinations[d].channel << " drew nothing";
            }
            auto equalized = equalize_splits(config, p, times, splits, history, usage);
            splits = std::move(equalized.splits);
            history = std::move(equalized.history);
            for (ViewEqualizer& view : views) view.measure(p, times);
            usage = usage_of(views);
        }
        EXPECT_EQ(usage.empty(), !shown) << "views shown and measured decide a usage";
    }
    EXPECT_GE(configs, 6) << "6 of the 8 corpus configs with a view equalizer plan";
}

}  // namespace
}  // namespace tessera::core
