// The frame loop: plan -> run -> measure -> equalize -> plan, the load
// equalizer inside the planner on sample configs and the Equalizer corpus,
// drawn in the corner scene.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "corner_scene.hpp"
#include "equalizer_corpus.hpp"
#include "tessera/core/initial_splits.hpp"
#include "tessera/core/load_equalizer.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {
namespace {

namespace fs = std::filesystem;
using test::imbalance;
using test::Scene;
using ::testing::HasSubstr;
using Mode = Equalizer::Mode;

// ---- the frame loop -----------------------------------------------------------

std::string read(const fs::path& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw std::runtime_error("cannot read " + path.string());
    std::ostringstream text;
    text << file.rdbuf();
    return text.str();
}

// The draw times of a plan in the synthetic scene: each draw task costs what
// its share of the destination (2D) or of the data (DB) costs.
std::vector<TaskTime> run(const FramePlan& plan, const Scene& scene, bool by_range) {
    std::vector<TaskTime> times;
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        for (std::size_t t = 0; t < plan.channels[c].tasks.size(); ++t) {
            const PlanTask& task = plan.channels[c].tasks[t];
            if (task.kind != TaskKind::draw) continue;
            const Destination& d = plan.destinations[static_cast<std::size_t>(task.destination)];
            const double time =
                by_range ? scene.time(task.range)
                         : scene.time(relative_viewport(d.size, task.destination_viewport));
            times.push_back({c, t, time});
        }
    }
    return times;
}

// The slowest over the fastest channel's total draw time.
double channel_imbalance(const FramePlan& plan, const std::vector<TaskTime>& times) {
    std::map<std::size_t, double> per_channel;
    for (const TaskTime& t : times) per_channel[t.channel] += t.time;
    double slowest = 0;
    double fastest = std::numeric_limits<double>::infinity();
    for (const auto& [channel, time] : per_channel) {
        slowest = std::max(slowest, time);
        fastest = std::min(fastest, time);
    }
    EXPECT_FALSE(per_channel.empty()) << plan.channels.size() << " channels drew nothing";
    return slowest / fastest;
}

struct LoopCase {
    const char* file;
    bool shared;    // from the Equalizer corpus rather than our configs/
    bool by_range;  // the scene's cost lies in the data (DB), not the image
};

void PrintTo(const LoopCase& c, std::ostream* os) { *os << c.file; }

class FrameLoop : public testing::TestWithParam<LoopCase> {};

std::string loop_name(const testing::TestParamInfo<LoopCase>& param) {
    std::string name = param.param.file;
    for (char& ch : name) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    }
    return name;
}

// plan -> run -> measure -> equalize -> plan: ten frames of a sample config
// balance its channels on the corner scene to the 1.15.
TEST_P(FrameLoop, BalancesTheChannelsOfASampleConfig) {
    const LoopCase& c = GetParam();
    const fs::path path =
        (c.shared ? support::equalizer_corpus() : fs::path(TESSERA_SOURCE_DIR) / "configs") /
        c.file;
    if (c.shared && !fs::exists(path)) GTEST_SKIP() << "no corpus config at " << path;
    const ConfigFile file = parse_config(read(path), c.file);
    ASSERT_FALSE(file.configs.empty());
    const Config& config = file.configs.front();
    Scene scene;
    PlanRequest request;
    request.window = PixelViewport{0, 0, 1280, 1024};
    double initial = 0;
    double last = 0;
    LoadHistory history;
    for (std::uint64_t frame = 0; frame <= 10; ++frame) {
        request.frame = frame;
        const FramePlan plan = plan_frame(config, request);
        const std::vector<TaskTime> times = run(plan, scene, c.by_range);
        last = channel_imbalance(plan, times);
        if (frame == 0) initial = last;
        const EqualizedSplits next = equalize_splits(config, plan, times, request.splits, history);
        EXPECT_THAT(next.ignored, testing::IsEmpty());
        EXPECT_FALSE(next.splits.empty());
        request.splits = next.splits;
        history = next.history;
    }
    std::cout << "[ load_equalizer ] frame loop " << c.file << ": channel imbalance " << initial
              << " at frame 0, " << last << " at frame 10\n";
    EXPECT_LE(last, 1.15);
}

INSTANTIATE_TEST_SUITE_P(LoadEqualizer, FrameLoop,
                         testing::Values(LoopCase{"2D-3.eqc", false, false},
                                         LoopCase{"DB-4-ds.eqc", false, true},
                                         LoopCase{"2-window.2D.lb.eqc", true, false},
                                         LoopCase{"2-window.DB.lb.eqc", true, true}),
                         loop_name);

// Every config of the Equalizer corpus with a load equalizer that the
// planner plans: the loop on a scene with its cost in one corner of the image
// and one end of the data balances every active equalizer's children to the
// issue's 1.15. Fifteen frames, since stress.2D.eqc has 9 children, more than
// the bound of 10 frames is asked for (2, 3, 4 and 7: CornerScene).
TEST(LoadEqualizer, FrameLoopBalancesEveryCorpusLoadEqualizer) {
    const fs::path corpus = support::equalizer_corpus();
    if (!fs::exists(corpus)) GTEST_SKIP() << "no corpus at " << corpus;
    Scene scene;
    int equalized = 0;
    for (const auto& entry : fs::directory_iterator(corpus)) {
        const std::string text = read(entry.path());
        if (text.find("load_equalizer") == std::string::npos) continue;
        const std::string name = entry.path().filename().string();
        const ConfigFile file = parse_config(text, name);
        if (file.configs.empty()) continue;
        const Config& config = file.configs.front();
        PlanRequest request;
        request.window = PixelViewport{0, 0, 1280, 1024};
        LoadHistory history;
        bool planned = true;
        for (std::uint64_t frame = 0; frame <= 15 && planned; ++frame) {
            request.frame = frame;
            FramePlan plan;
            try {
                plan = plan_frame(config, request);
            } catch (const std::exception& e) {
                // The planner refuses what it does not plan yet (DPlex, pixel
                // compounds, ...); that is the planner's test, not this one's.
                std::cout << "[ load_equalizer ] " << name << " not planned: " << e.what() << "\n";
                planned = false;
                break;
            }
            std::vector<TaskTime> times;
            for (std::size_t c = 0; c < plan.channels.size(); ++c) {
                for (std::size_t t = 0; t < plan.channels[c].tasks.size(); ++t) {
                    const PlanTask& task = plan.channels[c].tasks[t];
                    if (task.kind != TaskKind::draw) continue;
                    const Destination& d =
                        plan.destinations[static_cast<std::size_t>(task.destination)];
                    times.push_back(
                        {c, t,
                         scene.time(relative_viewport(d.size, task.destination_viewport),
                                    task.range)});
                }
            }
            const EqualizedSplits next =
                equalize_splits(config, plan, times, request.splits, history);
            EXPECT_THAT(next.ignored, testing::IsEmpty()) << name;
            request.splits = next.splits;
            history = next.history;
        }
        if (!planned) continue;
        for (const auto& [path, samples] : history) {
            ++equalized;
            const double last = imbalance(samples);
            std::cout << "[ load_equalizer ] " << name << " compound " << path << ": "
                      << samples.size() << " children, imbalance at frame 15 " << last << "\n";
            EXPECT_LE(last, 1.15) << name << " compound " << path;
        }
    }
    EXPECT_GT(equalized, 0);
}

TEST(LoadEqualizer, FrameLoopKeepsTheSplitOfAnUntimedFrame) {
    const ConfigFile file =
        parse_config(read(fs::path(TESSERA_SOURCE_DIR) / "configs" / "2D-3.eqc"), "2D-3.eqc");
    const Config& config = file.configs.front();
    PlanRequest request;
    request.window = PixelViewport{0, 0, 1280, 1024};
    const FramePlan plan = plan_frame(config, request);
    std::vector<TaskTime> times = run(plan, Scene{}, false);
    times.pop_back();
    const EqualizedSplits next = equalize_splits(config, plan, times, {});
    ASSERT_EQ(next.ignored.size(), 1u);
    EXPECT_THAT(next.ignored[0], HasSubstr("has a draw task without a time"));
    ASSERT_EQ(next.splits.size(), 1u);
    EXPECT_EQ(next.splits.begin()->second.viewports, initial_split(Mode::vertical, 3).viewports);
}

TEST(LoadEqualizer, FrameLoopRejectsATimeForATaskThePlanLacks) {
    const ConfigFile file =
        parse_config(read(fs::path(TESSERA_SOURCE_DIR) / "configs" / "2D-3.eqc"), "2D-3.eqc");
    const FramePlan plan = plan_frame(file.configs.front(), PlanRequest{});
    const std::vector<TaskTime> times{{99, 0, 1}};
    EXPECT_THAT([&] { equalize_splits(file.configs.front(), plan, times, {}); },
                testing::ThrowsMessage<std::invalid_argument>(
                    HasSubstr("time for task 0 of channel 99; the plan has no such task")));
}

}  // namespace
}  // namespace tessera::core
