#include "tessera/server/inventory.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tessera::server {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

constexpr milliseconds timeout{3000};

// Time points of a fake clock: the inventory reads none of its own.
TimePoint at(int ms) { return TimePoint{} + milliseconds(ms); }

Registration agent_with_pipes(const std::string& name, int pipes, const std::string& host = "h1") {
    Registration registration{name, host, {}};
    for (int i = 0; i < pipes; ++i) {
        registration.pipes.push_back(
            PipeCapability{i, "egl", "4.5 (Core Profile) Mesa", "llvmpipe", 1u << 30});
    }
    return registration;
}

TEST(Inventory, RegisterListsTheAgentAliveWithFreePipes) {
    Inventory inventory(timeout);
    const auto outcome = inventory.register_agent(agent_with_pipes("a", 2), "conn-a", at(0));
    ASSERT_TRUE(outcome.accepted()) << outcome.message;
    EXPECT_EQ(outcome.agent_id, "agent-1");
    ASSERT_EQ(inventory.agents().size(), 1u);
    const Agent& agent = inventory.agents()[0];
    EXPECT_EQ(agent.name, "a");
    EXPECT_EQ(agent.host, "h1");
    EXPECT_EQ(agent.state, AgentState::alive);
    ASSERT_EQ(agent.pipes.size(), 2u);
    EXPECT_EQ(agent.pipes[1].capability.index, 1);
    EXPECT_EQ(agent.pipes[1].capability.gl_renderer, "llvmpipe");
    EXPECT_TRUE(agent.pipes[0].holder.empty());
}

TEST(Inventory, AgentsGetDistinctIdsInRegistrationOrder) {
    Inventory inventory(timeout);
    EXPECT_EQ(inventory.register_agent(agent_with_pipes("a", 1), "c1", at(0)).agent_id, "agent-1");
    EXPECT_EQ(inventory.register_agent(agent_with_pipes("b", 1), "c2", at(0)).agent_id, "agent-2");
    EXPECT_EQ(inventory.agents()[1].name, "b");
}

TEST(Inventory, HeartbeatsKeepAnAgentAlivePastTheTimeout) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    for (int t = 500; t <= 10000; t += 500) {
        ASSERT_TRUE(inventory.heartbeat(id, "c", at(t)).accepted());
        EXPECT_TRUE(inventory.expire(at(t)).empty());
    }
    EXPECT_EQ(inventory.agents()[0].state, AgentState::alive);
    EXPECT_EQ(inventory.agents()[0].last_seen, at(10000));
}

TEST(Inventory, SilenceLongerThanTheTimeoutMakesAnAgentLostOnce) {
    Inventory inventory(timeout);
    inventory.register_agent(agent_with_pipes("a", 1), "c", at(0));
    EXPECT_TRUE(inventory.expire(at(3000)).empty()) << "exactly the timeout is not yet late";
    const auto lost = inventory.expire(at(3001));
    ASSERT_EQ(lost.size(), 1u);
    EXPECT_EQ(lost[0].name, "a");
    EXPECT_EQ(inventory.agents()[0].state, AgentState::lost);
    EXPECT_TRUE(inventory.expire(at(9000)).empty()) << "a lost agent is reported once";
}

TEST(Inventory, OnlyTheSilentAgentIsLost) {
    Inventory inventory(timeout);
    inventory.register_agent(agent_with_pipes("quiet", 1), "c1", at(0));
    const auto id = inventory.register_agent(agent_with_pipes("talker", 1), "c2", at(0)).agent_id;
    inventory.heartbeat(id, "c2", at(2500));
    const auto lost = inventory.expire(at(4000));
    ASSERT_EQ(lost.size(), 1u);
    EXPECT_EQ(lost[0].name, "quiet");
    EXPECT_EQ(inventory.find(id)->state, AgentState::alive);
}

TEST(Inventory, HeartbeatOfALostAgentAsksItToRegisterAgain) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    inventory.expire(at(5000));
    const auto outcome = inventory.heartbeat(id, "c", at(5100));
    ASSERT_FALSE(outcome.accepted());
    EXPECT_EQ(outcome.refusal, Refusal::unknown_agent);
    EXPECT_THAT(outcome.message, HasSubstr("declared lost"));
    EXPECT_THAT(outcome.message, HasSubstr("register again"));
}

TEST(Inventory, HeartbeatWithAnUnknownIdIsRefused) {
    Inventory inventory(timeout);
    const auto outcome = inventory.heartbeat("agent-7", "c", at(0));
    EXPECT_EQ(outcome.refusal, Refusal::unknown_agent);
    EXPECT_THAT(outcome.message, HasSubstr("'agent-7'"));
}

TEST(Inventory, HeartbeatFromAnotherConnectionIsRefused) {
    // After a server restart ids are issued anew: an old agent's id may now
    // name another agent, and only the connection tells them apart.
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c1", at(0)).agent_id;
    EXPECT_EQ(inventory.heartbeat(id, "c2", at(100)).refusal, Refusal::unknown_agent);
    EXPECT_EQ(inventory.agents()[0].last_seen, at(0));
}

TEST(Inventory, DuplicateNameAliveOnAnotherConnectionIsRefused) {
    Inventory inventory(timeout);
    inventory.register_agent(agent_with_pipes("a", 1, "h1"), "c1", at(0));
    const auto outcome = inventory.register_agent(agent_with_pipes("a", 1, "h2"), "c2", at(100));
    ASSERT_FALSE(outcome.accepted());
    EXPECT_EQ(outcome.refusal, Refusal::name_taken);
    EXPECT_THAT(outcome.message, HasSubstr("'a' is taken by agent-1 on host 'h1'"));
    ASSERT_EQ(inventory.agents().size(), 1u);
    EXPECT_EQ(inventory.agents()[0].connection, "c1");
}

TEST(Inventory, DuplicateNameOfALostAgentIsReboundToTheNewConnection) {
    Inventory inventory(timeout);
    const auto old_id = inventory.register_agent(agent_with_pipes("a", 1), "c1", at(0)).agent_id;
    ASSERT_TRUE(inventory.hold(old_id, 0, "session-1").accepted());
    inventory.expire(at(4000));
    const auto outcome = inventory.register_agent(agent_with_pipes("a", 2), "c2", at(4100));
    ASSERT_TRUE(outcome.accepted()) << outcome.message;
    EXPECT_NE(outcome.agent_id, old_id);
    EXPECT_THAT(outcome.message, HasSubstr("rebound"));
    ASSERT_EQ(inventory.agents().size(), 1u);
    const Agent& agent = inventory.agents()[0];
    EXPECT_EQ(agent.connection, "c2");
    EXPECT_EQ(agent.state, AgentState::alive);
    ASSERT_EQ(agent.pipes.size(), 2u);
    EXPECT_TRUE(agent.pipes[0].holder.empty()) << "the new process runs none of the old clients";
    EXPECT_EQ(inventory.heartbeat(old_id, "c1", at(4200)).refusal, Refusal::unknown_agent);
}

TEST(Inventory, RegisterSentAgainOnTheSameConnectionKeepsIdAndHolds) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    inventory.hold(id, 0, "session-1");
    const auto outcome = inventory.register_agent(agent_with_pipes("a", 1), "c", at(200));
    ASSERT_TRUE(outcome.accepted());
    EXPECT_EQ(outcome.agent_id, id);
    EXPECT_EQ(inventory.agents()[0].pipes[0].holder, "session-1");
    EXPECT_EQ(inventory.agents()[0].last_seen, at(200));
}

TEST(Inventory, LeaveRemovesTheAgent) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    inventory.register_agent(agent_with_pipes("b", 1), "c2", at(0));
    const auto outcome = inventory.leave(id, "c");
    ASSERT_TRUE(outcome.accepted());
    EXPECT_THAT(outcome.message, HasSubstr("'a' (agent-1) left"));
    ASSERT_EQ(inventory.agents().size(), 1u);
    EXPECT_EQ(inventory.agents()[0].name, "b");
    EXPECT_EQ(inventory.find(id), nullptr);
    EXPECT_TRUE(inventory.register_agent(agent_with_pipes("a", 1), "c3", at(10)).accepted())
        << "the name is free again";
}

TEST(Inventory, LeaveFromAnotherConnectionIsRefused) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    EXPECT_EQ(inventory.leave(id, "intruder").refusal, Refusal::unknown_agent);
    EXPECT_EQ(inventory.agents().size(), 1u);
}

TEST(Inventory, HoldAndReleasePipesForAHolder) {
    Inventory inventory(timeout);
    const auto a = inventory.register_agent(agent_with_pipes("a", 2), "c1", at(0)).agent_id;
    const auto b = inventory.register_agent(agent_with_pipes("b", 1), "c2", at(0)).agent_id;
    ASSERT_TRUE(inventory.hold(a, 1, "s1").accepted());
    ASSERT_TRUE(inventory.hold(b, 0, "s1").accepted());
    ASSERT_TRUE(inventory.hold(a, 0, "s2").accepted());
    const auto taken = inventory.hold(a, 1, "s2");
    EXPECT_EQ(taken.refusal, Refusal::pipe_taken);
    EXPECT_THAT(taken.message, HasSubstr("held by 's1'"));
    EXPECT_EQ(inventory.release("s1"), 2);
    EXPECT_TRUE(inventory.agents()[0].pipes[1].holder.empty());
    EXPECT_EQ(inventory.agents()[0].pipes[0].holder, "s2");
}

TEST(Inventory, APipeIsSharedOnlyBetweenSessionsThatShareTheirPipes) {
    Inventory inventory(timeout);
    const auto a = inventory.register_agent(agent_with_pipes("a", 2), "c1", at(0)).agent_id;
    ASSERT_TRUE(inventory.hold(a, 0, "s1", true).accepted());
    ASSERT_TRUE(inventory.hold(a, 1, "s9").accepted());
    EXPECT_THAT(inventory.hold(a, 0, "s2").message, HasSubstr("only with sessions that share"));
    EXPECT_THAT(inventory.hold(a, 1, "s2", true).message, HasSubstr("held by 's9'"))
        << "a session that does not share keeps its pipe";
    ASSERT_TRUE(inventory.hold(a, 0, "s2", true).accepted());
    ASSERT_TRUE(inventory.hold(a, 0, "s3", true).accepted());
    EXPECT_THAT(inventory.hold(a, 0, "s3", true).message, HasSubstr("already"));
    const PipeSlot& slot = inventory.agents()[0].pipes[0];
    EXPECT_EQ(slot.holder, "s1");
    EXPECT_EQ(slot.sharers, (std::vector<std::string>{"s2", "s3"}));
    // The holder leaves: the first sharer holds it; the last one frees it.
    EXPECT_EQ(inventory.release("s1"), 1);
    EXPECT_EQ(inventory.agents()[0].pipes[0].holder, "s2");
    EXPECT_EQ(inventory.release("s3"), 1);
    EXPECT_EQ(inventory.release("s2"), 1);
    EXPECT_TRUE(inventory.agents()[0].pipes[0].holder.empty());
    EXPECT_FALSE(inventory.agents()[0].pipes[0].shared);
    EXPECT_TRUE(inventory.hold(a, 0, "s4").accepted()) << "free again, for anyone";
}

TEST(Inventory, HoldRefusesMissingPipesLostAgentsAndEmptyHolders) {
    Inventory inventory(timeout);
    const auto id = inventory.register_agent(agent_with_pipes("a", 1), "c", at(0)).agent_id;
    EXPECT_THAT(inventory.hold(id, 3, "s").message, HasSubstr("has no pipe 3"));
    EXPECT_THAT(inventory.hold(id, 0, "").message, HasSubstr("holder is empty"));
    EXPECT_EQ(inventory.hold("agent-9", 0, "s").refusal, Refusal::unknown_agent);
    inventory.expire(at(5000));
    EXPECT_THAT(inventory.hold(id, 0, "s").message, HasSubstr("is lost"));
}

struct MalformedCase {
    const char* what;
    Registration registration;
    const char* message;
};

class MalformedRegistration : public ::testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedRegistration, IsRefusedWithItsFaultAndChangesNothing) {
    Inventory inventory(timeout);
    const auto outcome = inventory.register_agent(GetParam().registration, "c", at(0));
    ASSERT_FALSE(outcome.accepted());
    EXPECT_EQ(outcome.refusal, Refusal::invalid_registration);
    EXPECT_THAT(outcome.message, HasSubstr(GetParam().message));
    EXPECT_TRUE(inventory.agents().empty());
}

Registration with_pipe_indices(std::vector<int> indices) {
    Registration registration{"a", "h", {}};
    for (int i : indices) registration.pipes.push_back(PipeCapability{i, "egl", {}, {}, 0});
    return registration;
}

INSTANTIATE_TEST_SUITE_P(
    Inventory, MalformedRegistration,
    ::testing::Values(
        MalformedCase{"EmptyName", agent_with_pipes("", 1), "the agent name is empty"},
        MalformedCase{"LongName", agent_with_pipes(std::string(65, 'n'), 1),
                      "agent name of 65 characters, expected at most 64"},
        MalformedCase{"NameWithSpace", agent_with_pipes("a b", 1),
                      "has a character outside [A-Za-z0-9._-]"},
        MalformedCase{"NoPipes", agent_with_pipes("a", 0), "no pipes, expected at least one"},
        MalformedCase{"TooManyPipes", agent_with_pipes("a", 65), "65 pipes, expected at most 64"},
        MalformedCase{"PipeIndexTwice", with_pipe_indices({0, 1, 0}), "pipe index 0 given twice"},
        MalformedCase{"NegativePipeIndex", with_pipe_indices({-1}), "pipe index -1"},
        MalformedCase{"LongHost", agent_with_pipes("a", 1, std::string(256, 'h')),
                      "host name of 256 characters"}),
    [](const auto& test) { return std::string(test.param.what); });

}  // namespace
}  // namespace tessera::server
