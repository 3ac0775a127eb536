#include "tessera/server/placement.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "tessera/core/parse.hpp"

namespace tessera::server {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

core::Config sample(const std::string& name) {
    const std::string path = std::string(TESSERA_SOURCE_DIR) + "/configs/" + name;
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::stringstream text;
    text << in.rdbuf();
    auto file = core::parse_config(text.str(), name);
    return file.configs.at(0);
}

Agent agent(const std::string& id, const std::string& name, const std::string& host, int pipes) {
    Agent a{id, name, host, "conn-" + id, {}, AgentState::alive, TimePoint{}};
    for (int i = 0; i < pipes; ++i)
        a.pipes.emplace_back().capability = PipeCapability{i, "egl", {}, {}, 0};
    return a;
}

std::vector<std::string> agents_of(const Placement& placement) {
    std::vector<std::string> names;
    for (const auto& pipe : placement.pipes) names.push_back(pipe.agent_name);
    return names;
}

TEST(Placement, OneWindowGoesToTheFirstAgent) {
    const auto placement = place(sample("1-window.eqc"), {agent("agent-1", "local-0", "vm", 1),
                                                          agent("agent-2", "local-1", "vm", 1)});
    ASSERT_EQ(placement.pipes.size(), 1u);
    EXPECT_EQ(placement.pipes[0], (PipePlacement{"node1", "pipe1", "agent-1", "local-0", 0}));
}

TEST(Placement, UnknownConnectionHostnamesPlaceAnywhereSpreadOverAgents) {
    // 2D-4 names hosts render2..4, which this cluster does not have.
    const auto placement =
        place(sample("2D-4.eqc"),
              {agent("agent-1", "local-0", "vm", 1), agent("agent-2", "local-1", "vm", 1),
               agent("agent-3", "local-2", "vm", 1), agent("agent-4", "local-3", "vm", 1)});
    EXPECT_EQ(agents_of(placement),
              (std::vector<std::string>{"local-0", "local-1", "local-2", "local-3"}));
    EXPECT_EQ(placement.pipes[3].node, "node4");
}

TEST(Placement, ConnectionHostnameMatchingAnAgentNameBindsTheNode) {
    const auto placement = place(sample("2D-2.eqc"), {agent("agent-1", "render2", "h2", 1),
                                                      agent("agent-2", "other", "h1", 1)});
    EXPECT_EQ(agents_of(placement), (std::vector<std::string>{"other", "render2"}))
        << "node2 names render2; node1 takes what is left";
}

TEST(Placement, ConnectionHostnameMatchingAnAgentHostBindsTheNode) {
    const auto placement = place(sample("2D-2.eqc"), {agent("agent-1", "a", "render2", 1),
                                                      agent("agent-2", "b", "elsewhere", 1)});
    EXPECT_EQ(placement.pipes[1].node, "node2");
    EXPECT_EQ(placement.pipes[1].agent_name, "a");
}

TEST(Placement, BoundHostWithoutFreePipesNamesTheNode) {
    auto busy = agent("agent-1", "render2", "h2", 1);
    busy.pipes[0].holder = "session-1";
    try {
        place(sample("2D-2.eqc"), {busy, agent("agent-2", "a", "h1", 2)});
        FAIL() << "expected a PlacementError";
    } catch (const PlacementError& e) {
        EXPECT_THAT(e.what(),
                    AllOf(HasSubstr("node 'node2' (2D-2.eqc:21:9)"), HasSubstr("on host 'render2'"),
                          HasSubstr("none has that many free")));
    }
}

TEST(Placement, NodesShareAnAgentWithPipesEnough) {
    const auto placement = place(sample("2D-2.eqc"), {agent("agent-1", "big", "h", 2)});
    ASSERT_EQ(placement.pipes.size(), 2u);
    EXPECT_EQ(placement.pipes[0].agent_name, "big");
    EXPECT_EQ(placement.pipes[1].agent_name, "big");
    EXPECT_NE(placement.pipes[0].pipe_index, placement.pipes[1].pipe_index);
}

TEST(Placement, TooFewPipesNamesTheNodeThatDidNotFit) {
    try {
        place(sample("2D-3.eqc"),
              {agent("agent-1", "local-0", "vm", 1), agent("agent-2", "local-1", "vm", 1)});
        FAIL() << "expected a PlacementError";
    } catch (const PlacementError& e) {
        EXPECT_THAT(e.what(), AllOf(HasSubstr("node 'node3'"), HasSubstr("needs 1 pipe(s)"),
                                    HasSubstr("'local-0' on 'vm' with 0 free")));
    }
}

TEST(Placement, ANodesPipesStayOnOneAgent) {
    // cave1 has two pipes: two one-pipe agents cannot run it.
    try {
        place(sample("cave-4.eqc"), {agent("agent-1", "x", "h", 1), agent("agent-2", "y", "h", 1),
                                     agent("agent-3", "z", "h", 1)});
        FAIL() << "expected a PlacementError";
    } catch (const PlacementError& e) {
        EXPECT_THAT(e.what(), HasSubstr("node 'cave1'"));
        EXPECT_THAT(e.what(), HasSubstr("needs 2 pipe(s) on one agent"));
    }
}

TEST(Placement, DevicesPickTheAgentsPipeOfThatIndex) {
    // cave1's pipes name devices 1 and 0 in reverse of the free order they
    // would get otherwise only if the rule were ignored: check both.
    auto config = sample("cave-4.eqc");
    config.nodes[0].pipes[0].device = 1;
    config.nodes[0].pipes[1].device = 0;
    const auto placement =
        place(config, {agent("agent-1", "cave2", "h2", 1), agent("agent-2", "cave1", "h1", 2)});
    ASSERT_EQ(placement.pipes.size(), 3u);
    EXPECT_EQ(placement.pipes[0], (PipePlacement{"cave1", "gpu0", "agent-2", "cave1", 1}));
    EXPECT_EQ(placement.pipes[1], (PipePlacement{"cave1", "gpu1", "agent-2", "cave1", 0}));
    EXPECT_EQ(placement.pipes[2], (PipePlacement{"cave2", "gpu0", "agent-1", "cave2", 0}));
}

TEST(Placement, HostAttributeIsARequirement) {
    auto config = sample("1-window.eqc");
    config.nodes[0].host = "gpu-box";
    try {
        place(config, {agent("agent-1", "local-0", "vm", 4)});
        FAIL() << "expected a PlacementError";
    } catch (const PlacementError& e) {
        EXPECT_THAT(e.what(), AllOf(HasSubstr("node 'node1'"),
                                    HasSubstr("no alive agent is named or on host 'gpu-box'")));
    }
    const auto placement =
        place(config, {agent("agent-1", "local-0", "vm", 4), agent("agent-2", "b", "gpu-box", 1)});
    EXPECT_EQ(placement.pipes[0].agent_name, "b");
}

TEST(Placement, LostAgentsAndHeldPipesAreNotUsed) {
    auto lost = agent("agent-1", "gone", "h", 1);
    lost.state = AgentState::lost;
    auto held = agent("agent-2", "busy", "h", 2);
    held.pipes[0].holder = "session-1";
    const auto placement = place(sample("1-window.eqc"), {lost, held});
    EXPECT_EQ(placement.pipes[0], (PipePlacement{"node1", "pipe1", "agent-2", "busy", 1}));
}

TEST(Placement, NoAgentsNamesTheFirstNode) {
    try {
        place(sample("1-window.eqc"), {});
        FAIL() << "expected a PlacementError";
    } catch (const PlacementError& e) {
        EXPECT_THAT(e.what(), AllOf(HasSubstr("node 'node1'"), HasSubstr("no alive agents")));
    }
}

TEST(Placement, EverySampleConfigFitsFourAgentsOfTwoPipes) {
    const std::vector<Agent> agents{agent("agent-1", "a", "h", 2), agent("agent-2", "b", "h", 2),
                                    agent("agent-3", "c", "h", 2), agent("agent-4", "d", "h", 2)};
    for (const char* name :
         {"1-window.eqc", "2D-2.eqc", "2D-3.eqc", "2D-4.eqc", "DB-2-ds.eqc", "DB-3-ds.eqc",
          "DB-4-bs.eqc", "DB-4-ds.eqc", "DB-6-rk.eqc", "cave-4.eqc", "eye-2D.eqc", "eye.eqc",
          "volume-DB-alpha.eqc", "wall-2x2.eqc"}) {
        SCOPED_TRACE(name);
        const auto config = sample(name);
        std::size_t pipes = 0;
        for (const auto& node : config.nodes) pipes += node.pipes.size();
        const auto placement = place(config, agents);
        EXPECT_EQ(placement.pipes.size(), pipes);
        std::set<std::pair<std::string, int>> used;
        for (const auto& pipe : placement.pipes) {
            EXPECT_TRUE(used.insert({pipe.agent_id, pipe.pipe_index}).second)
                << pipe.node << "/" << pipe.pipe << " shares a pipe";
        }
    }
}

}  // namespace
}  // namespace tessera::server
