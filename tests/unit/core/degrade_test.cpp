// A config without its lost nodes (degrade.cpp): the shares of the lost
// children go to their siblings, a lost destination moves to a child left,
// and what would lose part of the picture is refused saying why.
#include "tessera/core/degrade.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/print.hpp"

namespace tessera::core {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

Config sample(const std::string& name) {
    std::ifstream in(fs::path(TESSERA_SOURCE_DIR) / "configs" / name);
    std::stringstream text;
    text << in.rdbuf();
    return parse_config(text.str(), name).configs.front();
}

Config inline_config(const std::string& text) {
    return parse_config("#Equalizer 1.1 ascii\nserver { config {\n" + text + "\n} }\n", "d.eqc")
        .configs.front();
}

std::vector<std::string> node_names(const Config& config) {
    std::vector<std::string> names;
    for (const Node& node : config.nodes) names.push_back(node.name);
    return names;
}

// The draw tasks of a plan: channel and range, or channel and viewport.
std::vector<std::string> draws(const Config& config) {
    const FramePlan plan = plan_frame(config, PlanRequest{});
    std::vector<std::string> out;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            if (task.kind != TaskKind::draw) continue;
            const auto& v = task.destination_viewport;
            out.push_back(channel.channel + " " + std::to_string(task.range.start).substr(0, 4) +
                          "-" + std::to_string(task.range.end).substr(0, 4) + " " +
                          std::to_string(v.x) + "," + std::to_string(v.y) + " " +
                          std::to_string(v.w) + "x" + std::to_string(v.h));
        }
    }
    return out;
}

std::string refusal(const Config& config, const std::set<std::string>& lost) {
    try {
        (void)degrade(config, lost);
    } catch (const DegradeRefused& e) {
        return e.what();
    }
    return "not refused";
}

TEST(Degrade, TheRangesOfALostNodeGoToTheChildrenLeft) {
    const Degraded d = degrade(sample("DB-3-ds.eqc"), {"node3"});
    EXPECT_THAT(node_names(d.config), ElementsAre("node1", "node2"));
    const auto& root = d.config.compounds.front();
    ASSERT_EQ(root.children.size(), 2u);
    EXPECT_EQ(root.children[0].range, (Range{0, .5}));
    EXPECT_EQ(root.children[1].range, (Range{.5, 1}));
    EXPECT_THAT(draws(d.config), ElementsAre("channel1 0.00-0.50 0,0 1280x1024",
                                             "channel2 0.50-1.00 0,0 1280x1024"));
    ASSERT_EQ(d.changes.size(), 1u);
    EXPECT_THAT(d.changes[0], HasSubstr("compound 0.2"));
    EXPECT_THAT(d.changes[0], HasSubstr("ranges [0 0.5], [0.5 1]"));
}

TEST(Degrade, ALostDestinationMovesToTheFirstChildLeft) {
    const Degraded d = degrade(sample("DB-3-ds.eqc"), {"node1"});
    EXPECT_THAT(node_names(d.config), ElementsAre("node2", "node3"));
    const FramePlan plan = plan_frame(d.config, PlanRequest{});
    ASSERT_EQ(plan.destinations.size(), 1u);
    EXPECT_EQ(plan.destinations[0].channel, "channel2");
    EXPECT_EQ(plan.destinations[0].size.w, 1280);
    EXPECT_THAT(draws(d.config), ElementsAre("channel2 0.00-0.50 0,0 1280x1024",
                                             "channel3 0.50-1.00 0,0 1280x1024"));
    EXPECT_THAT(d.changes.back(),
                HasSubstr("moved from channel \"channel1\" of lost node node1 to channel "
                          "\"channel2\" of node node2"));
}

TEST(Degrade, TheViewportsOfALostNodeGoToTheChildrenLeft) {
    const Degraded d = degrade(sample("2D-2.eqc"), {"node2"});
    EXPECT_THAT(draws(d.config), ElementsAre("channel1 0.00-1.00 0,0 1280x1024"));
    EXPECT_TRUE(d.config.compounds.front().input_frames.empty())
        << "the lost child's output frame is no input any more";
}

TEST(Degrade, AnEqualizerSplitsAmongTheChildrenLeft) {
    const Config config = sample("2D-4-lb.eqc");
    const Degraded d = degrade(config, {"node3"});
    const auto tiles = draws(d.config);
    ASSERT_EQ(tiles.size(), 3u);
    // The even split of three: a column of a third beside two tiles, the
    // whole window drawn once.
    EXPECT_THAT(tiles,
                ElementsAre("channel1 0.00-1.00 0,0 427x1024", "channel2 0.00-1.00 427,0 853x512",
                            "channel4 0.00-1.00 427,512 853x512"));
    EXPECT_THAT(d.changes.front(), HasSubstr("its equalizer splits among the 3 children left"));
}

TEST(Degrade, TheResultPrintsAndReadsBackTheSame) {
    // Unnamed resources get the names they had: indices shift without the
    // lost nodes, and the session's events and placement name them.
    const Config config = inline_config(R"(
  appNode { pipe { window { viewport [ 0 0 64 64 ] channel {} } } }
  node { pipe { window { viewport [ 0 0 64 64 ] channel {} } } }
  node { pipe { window { viewport [ 0 0 64 64 ] channel {} } } }
  compound { channel "channel0" buffer [ COLOR DEPTH ] compositing direct_send
    compound { range [ 0 .5 ] }
    compound { channel "channel1" range [ .5 .75 ] }
    compound { channel "channel2" range [ .75 1 ] } })");
    const Degraded d = degrade(config, {"node1"});
    EXPECT_THAT(node_names(d.config), ElementsAre("node0", "node2"));
    EXPECT_EQ(d.config.nodes[1].pipes[0].windows[0].channels[0].name, "channel2");
    ConfigFile file;
    file.version = "1.1";
    file.configs.push_back(d.config);
    EXPECT_EQ(parse_config(print_config(file), "printed.eqc"), file);
    EXPECT_EQ(d.config.compounds[0].children[1].range, (Range{.5, 1}));
}

TEST(Degrade, NodesThatAreNotThereAreAnError) {
    EXPECT_THROW((void)degrade(sample("DB-3-ds.eqc"), {"node9"}), std::invalid_argument);
}

TEST(Degrade, EveryNodeLostIsRefused) {
    EXPECT_THAT(refusal(sample("DB-3-ds.eqc"), {"node1", "node2", "node3"}),
                HasSubstr("no child of it is left"));
}

TEST(Degrade, ALostEyePassIsRefused) {
    const Config config = inline_config(R"(
  appNode { pipe { window { viewport [ 0 0 64 64 ] channel { name "a" } } } }
  node { pipe { window { viewport [ 0 0 64 64 ] channel { name "b" } } } }
  compound { channel "a" eye [ LEFT RIGHT ]
    compound { eye [ LEFT ] }
    compound { channel "b" eye [ RIGHT ] outputframe { name "right" } }
    inputframe { name "right" } })");
    EXPECT_THAT(refusal(config, {"node1"}),
                HasSubstr("compound 0.1 is lost and has neither a range nor a viewport"));
}

TEST(Degrade, ALostDestinationOfSeveralIsRefused) {
    EXPECT_THAT(refusal(sample("wall-2x2.eqc"), {"node2"}), HasSubstr("no child of it is left"));
}

TEST(Degrade, ALostChildThatCompositedOthersFramesIsRefused) {
    // Direct send written out: each child composites its half of the
    // picture from the other's frame; the lost one's half would be lost.
    const Config config = inline_config(R"(
  appNode { pipe { window { viewport [ 0 0 64 64 ] channel { name "a" } } } }
  node { pipe { window { viewport [ 0 0 64 64 ] channel { name "b" } } } }
  compound { channel "a" buffer [ COLOR DEPTH ]
    compound { range [ 0 .5 ]
      outputframe { name "a.top" viewport [ 0 .5 1 .5 ] }
      inputframe { name "b.bottom" } }
    compound { channel "b" range [ .5 1 ]
      outputframe { name "b.bottom" viewport [ 0 0 1 .5 ] }
      inputframe { name "a.top" }
      outputframe { name "b.top" viewport [ 0 .5 1 .5 ] } }
    inputframe { name "b.top" } })");
    EXPECT_THAT(refusal(config, {"node1"}),
                HasSubstr("compound 0.1 on lost node node1 composited frame \"a.top\""));
}

}  // namespace
}  // namespace tessera::core
