// Sessions that share pipes take turns at them.
#include "tessera/server/pipe_turns.hpp"

#include <gtest/gtest.h>

namespace tessera::server {
namespace {

using Ids = std::vector<std::string>;

const PipeName p0{"render-0", 0};
const PipeName p1{"render-1", 0};

TurnState wants() { return {true, false}; }
TurnState busy() { return {false, true}; }
TurnState both() { return {true, true}; }

// Issues what next() answers, one frame each, as the control loop does.
Ids issue(PipeTurns& turns, const std::map<std::string, TurnState>& states) {
    const Ids picked = turns.next(states);
    for (const auto& id : picked) turns.served(id);
    return picked;
}

TEST(PipeTurns, ASessionAloneOnItsPipesKeepsItsFramesInFlight) {
    PipeTurns turns;
    turns.join("s1", {p0});
    EXPECT_EQ(issue(turns, {{"s1", wants()}}), Ids{"s1"});
    EXPECT_EQ(issue(turns, {{"s1", both()}}), Ids{"s1"}) << "its own frame does not block it";
}

TEST(PipeTurns, TwoSessionsOnOnePipeAlternateFrameByFrame) {
    PipeTurns turns;
    turns.join("s1", {p0});
    turns.join("s2", {p0});
    // Both want: the one that joined first goes, the other waits for it.
    EXPECT_EQ(issue(turns, {{"s1", wants()}, {"s2", wants()}}), Ids{"s1"});
    EXPECT_EQ(issue(turns, {{"s1", both()}, {"s2", wants()}}), Ids{})
        << "s2 waits for s1's frame, and s1 waits behind s2";
    Ids order;
    std::map<std::string, TurnState> states{{"s1", wants()}, {"s2", wants()}};
    for (int frame = 0; frame < 6; ++frame) {
        const Ids picked = issue(turns, states);
        ASSERT_EQ(picked.size(), 1u) << "frame " << frame;
        order.push_back(picked.front());
    }
    EXPECT_EQ(order, (Ids{"s2", "s1", "s2", "s1", "s2", "s1"}));
}

TEST(PipeTurns, AContinuousSessionDoesNotStarveOneThatAsksNow) {
    PipeTurns turns;
    turns.join("busy", {p0});
    turns.join("on-demand", {p0});
    for (int frame = 0; frame < 5; ++frame) {
        EXPECT_EQ(issue(turns, {{"busy", wants()}}), Ids{"busy"});
    }
    EXPECT_EQ(issue(turns, {{"busy", both()}, {"on-demand", wants()}}), Ids{})
        << "the frame under way finishes first";
    EXPECT_EQ(issue(turns, {{"busy", wants()}, {"on-demand", wants()}}), Ids{"on-demand"});
}

TEST(PipeTurns, SessionsOnDifferentPipesDoNotWaitForEachOther) {
    PipeTurns turns;
    turns.join("s1", {p0});
    turns.join("s2", {p1});
    EXPECT_EQ(issue(turns, {{"s1", both()}, {"s2", both()}}), (Ids{"s1", "s2"}));
}

TEST(PipeTurns, AWaitingSessionHoldsItsPipesAgainstLaterOnes) {
    // s1 on p0 and p1 waits for s2's frame on p0; s3 on p1 alone would be
    // free, but it comes after s1, which needs p1 when p0 frees.
    PipeTurns turns;
    turns.join("s1", {p0, p1});
    turns.join("s2", {p0});
    turns.join("s3", {p1});
    turns.served("s2");
    turns.served("s3");
    EXPECT_EQ(turns.next({{"s1", wants()}, {"s2", busy()}, {"s3", wants()}}), Ids{});
    EXPECT_EQ(turns.next({{"s1", wants()}, {"s3", wants()}}), Ids{"s1"});
}

TEST(PipeTurns, ALeavingSessionFreesItsPipesAndTurns) {
    PipeTurns turns;
    turns.join("s1", {p0});
    turns.join("s2", {p0});
    EXPECT_EQ(turns.sharing_with("s1"), std::set<std::string>{"s2"});
    EXPECT_EQ(turns.next({{"s1", busy()}, {"s2", wants()}}), Ids{});
    turns.leave("s1");
    EXPECT_FALSE(turns.has("s1"));
    EXPECT_EQ(turns.next({{"s1", busy()}, {"s2", wants()}}), Ids{"s2"})
        << "a session that left counts no more, whatever its state";
    EXPECT_THROW(turns.join("s2", {p1}), std::invalid_argument);
}

}  // namespace
}  // namespace tessera::server
