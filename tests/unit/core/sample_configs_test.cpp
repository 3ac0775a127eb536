// Every sample config in configs/ parses, validates, plans, and shows what
// its opening comment says it demonstrates.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/validate.hpp"
#include "tessera/core/view_equalizer.hpp"

namespace tessera::core {
namespace {

namespace fs = std::filesystem;

const fs::path samples = fs::path(TESSERA_SOURCE_DIR) / "configs";

std::string read(const fs::path& path) {
    std::ifstream file(path, std::ios::binary);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
}

ConfigFile load(const std::string& name) { return parse_config(read(samples / name), name); }

FramePlan plan(const std::string& name) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 1280, 1024};
    return plan_frame(load(name), request);
}

int count(const FramePlan& plan, TaskKind kind) {
    int n = 0;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) n += task.kind == kind;
    }
    return n;
}

std::set<CompositeOp> ops(const FramePlan& plan) {
    std::set<CompositeOp> out;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            for (const FrameInput& input : task.input_frames) out.insert(input.op);
        }
    }
    return out;
}

TEST(SampleConfigs, EachParsesValidatesPlansAndOpensWithWhatItDemonstrates) {
    int seen = 0;
    for (const auto& entry : fs::directory_iterator(samples)) {
        if (entry.path().extension() != ".eqc") continue;
        ++seen;
        const std::string name = entry.path().filename().string();
        SCOPED_TRACE(name);
        std::istringstream lines(read(entry.path()));
        std::string header, comment;
        std::getline(lines, header);
        std::getline(lines, comment);
        EXPECT_EQ(header, "#Equalizer 1.1 ascii");
        EXPECT_THAT(comment, ::testing::StartsWith("# "));
        EXPECT_GT(comment.size(), 20u);
        const ConfigFile file = load(name);
        EXPECT_NO_THROW(validate(file));
        for (const Node& node : file.configs.at(0).nodes) EXPECT_FALSE(node.name.empty());
        const FramePlan planned = plan_frame(file, {});
        EXPECT_FALSE(planned.channels.empty());
        EXPECT_GT(count(planned, TaskKind::draw), 0);
    }
    EXPECT_GE(seen, 12);
}

TEST(SampleConfigs, SortFirstConfigsSendTilesToTheDestination) {
    EXPECT_EQ(plan("2D-2.eqc").channels.size(), 2u);
    EXPECT_EQ(plan("2D-3.eqc").channels.size(), 3u);
    EXPECT_EQ(plan("2D-4.eqc").channels.size(), 4u);
    for (const char* name : {"2D-2.eqc", "2D-3.eqc", "2D-4.eqc"}) {
        EXPECT_THAT(ops(plan(name)), ::testing::ElementsAre(CompositeOp::tile)) << name;
    }
}

TEST(SampleConfigs, DirectSendConfigsCompositeByDepthOnEveryNode) {
    for (const auto& [name, nodes] :
         {std::pair{"DB-2-ds.eqc", 2}, std::pair{"DB-3-ds.eqc", 3}, std::pair{"DB-4-ds.eqc", 4}}) {
        const FramePlan planned = plan(name);
        EXPECT_EQ(static_cast<int>(planned.channels.size()), nodes) << name;
        // Every channel assembles its own tile; the destination also the others.
        EXPECT_EQ(count(planned, TaskKind::assemble), nodes) << name;
        EXPECT_THAT(ops(planned), ::testing::ElementsAre(CompositeOp::tile, CompositeOp::depth));
    }
}

TEST(SampleConfigs, RadixKConfigCompositesInARoundOfThreesThenOneOfPairs) {
    const FramePlan planned = plan("DB-6-rk.eqc");
    EXPECT_EQ(planned.channels.size(), 6u);
    // Two rounds on every channel; the destination's second also takes the tiles.
    EXPECT_EQ(count(planned, TaskKind::assemble), 12);
    EXPECT_THAT(ops(planned), ::testing::ElementsAre(CompositeOp::tile, CompositeOp::depth));
}

TEST(SampleConfigs, DPlexConfigDrawsWholeFramesInTurns) {
    PlanRequest request;
    for (request.frame = 0; request.frame < 4; ++request.frame) {
        const FramePlan planned = plan_frame(load("DPlex-2.eqc"), request);
        ASSERT_EQ(count(planned, TaskKind::draw), 1) << "frame " << request.frame;
        std::string drew;
        for (const ChannelPlan& channel : planned.channels) {
            for (const PlanTask& task : channel.tasks) {
                if (task.kind == TaskKind::draw) drew = channel.channel;
            }
        }
        EXPECT_EQ(drew, request.frame % 2 == 0 ? "channel1" : "channel2");
        // The destination's own turn is in place; the other's is sent.
        EXPECT_EQ(count(planned, TaskKind::assemble), request.frame % 2 == 0 ? 0 : 1);
    }
}

TEST(SampleConfigs, VolumeConfigBlendsColorOnlySlabs) {
    EXPECT_THAT(ops(plan("volume-DB-alpha.eqc")), ::testing::ElementsAre(CompositeOp::alpha));
}

TEST(SampleConfigs, StereoConfigsRenderBothEyes) {
    for (const char* name : {"eye.eqc", "eye-2D.eqc", "cave-4.eqc", "eye-anaglyph.eqc"}) {
        std::set<Eye> eyes;
        for (const ChannelPlan& channel : plan(name).channels) {
            for (const PlanTask& task : channel.tasks) eyes.insert(task.eye);
        }
        EXPECT_THAT(eyes, ::testing::ElementsAre(Eye::left, Eye::right)) << name;
    }
}

TEST(SampleConfigs, AnaglyphConfigShowsBothEyesAsOneImage) {
    const FramePlan planned = plan("eye-anaglyph.eqc");
    ASSERT_EQ(planned.destinations.size(), 1u);
    EXPECT_EQ(planned.destinations[0].anaglyph, Anaglyph{});
    EXPECT_FALSE(plan("eye.eqc").destinations[0].anaglyph);
}

// Until measured, each segment draws on both pipes: four draws, each pipe
// helping the other's segment (the view equalizer takes them out by load).
TEST(SampleConfigs, ViewEqualizedWallDrawsEverySegmentOnBothPipesAtFirst) {
    const FramePlan planned = plan("wall-2-view.eqc");
    EXPECT_EQ(planned.destinations.size(), 2u);
    EXPECT_EQ(count(planned, TaskKind::draw), 4);
    const auto views = view_compounds(load("wall-2-view.eqc").configs.front());
    ASSERT_EQ(views.size(), 1u);
    EXPECT_EQ(views[0].leaves.size(), 2u);
}

TEST(SampleConfigs, WallSwapsItsFourScreensTogether) {
    const FramePlan planned = plan("wall-2x2.eqc");
    EXPECT_EQ(planned.destinations.size(), 4u);
    ASSERT_EQ(planned.swap_barriers.size(), 1u);
    EXPECT_EQ(planned.swap_barriers[0].size(), 4u);
}

TEST(SampleConfigs, CaveHasFourWallsOnTwoNodesAndThreePipes) {
    const FramePlan planned = plan("cave-4.eqc");
    EXPECT_EQ(planned.destinations.size(), 4u);
    std::set<std::string> nodes, pipes;
    for (const ChannelPlan& channel : planned.channels) {
        nodes.insert(channel.node);
        pipes.insert(channel.node + "/" + channel.pipe);
    }
    EXPECT_EQ(nodes.size(), 2u);
    EXPECT_EQ(pipes.size(), 3u);
    ASSERT_EQ(planned.swap_barriers.size(), 1u);
    EXPECT_EQ(planned.swap_barriers[0].size(), 4u);
}

}  // namespace
}  // namespace tessera::core
