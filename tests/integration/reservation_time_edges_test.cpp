// Reservations at the edges of time, end to end: windows that touch (one
// ends as the next begins, on the same pipe), a session whose deadline
// comes while it runs, a server killed just before a hand-over and started
// after it, and a window that passes while the server is down. Whatever
// happens, each pipe has one holder and every session that was accepted
// runs again.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "reservation_fixture.hpp"

namespace tessera::integration {
namespace {

using json = nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using std::chrono::system_clock;
using ::testing::HasSubstr;

using TimeEdges = ReservationFixture;

TEST_F(TimeEdges, TouchingWindowsHandThePipeFromOneOwnerToTheNextAtTheSharedSecond) {
    join_agents();
    const std::string a = application("a-lab"), c = application("c-lab");
    const auto first = ahead();
    const auto second = first + seconds(3);
    const std::string r1 = reservation(a, {{"pipe_ids", {"a/0"}}}, first, second).value("id", "");
    // Touching is not overlapping: accepted.
    const std::string r2 = reservation(c, {{"pipe_ids", {"a/0"}}}, second).value("id", "");
    ASSERT_FALSE(r2.empty());
    std::this_thread::sleep_until(first);
    const std::string a_session = open(a, "1-window", r1);
    EXPECT_EQ(holder_of(*server_, a_session), "a");
    // Its deadline is the next window's start.
    EXPECT_EQ(session(a, a_session).value("until", ""), rfc3339(second));

    std::this_thread::sleep_until(second);
    const std::string c_session = open(c, "1-window", r2);
    EXPECT_LT(system_clock::now() - second, seconds(2));
    EXPECT_EQ(holder_of(*server_, c_session), "a");
    // The session whose deadline came moved to the free pipe.
    ASSERT_TRUE(wait_until([&] { return state(a, a_session) == "running"; }, startup));
    EXPECT_EQ(holder_of(*server_, a_session), "b");
    EXPECT_FALSE(session(a, a_session).contains("until"));
}

TEST_F(TimeEdges, AServerKilledJustBeforeAHandOverHandsOverOnceWhenItComesBack) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(*server_, b_session), "a");
    const auto start = ahead();
    const std::string reservation = reserve(a, {{"pipe_ids", {"a/0"}}}, start);
    std::this_thread::sleep_until(start - milliseconds(500));
    kill_server();
    std::this_thread::sleep_until(start + milliseconds(500));
    start_server_for_agents();

    // B's session, accepted before, runs again, and not on the pipe that
    // is A's now; A's session has that pipe.
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup))
        << server_->log();
    EXPECT_EQ(holder_of(*server_, b_session), "b");
    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_EQ(holder_of(*server_, a_session), "a");
    // One holder per pipe, and no third.
    const auto nodes = api<v1::ListNodesResponse>(*server_, "GET", "/v1/nodes");
    std::multimap<std::string, std::string> holders;
    for (const auto& node : nodes.nodes()) {
        for (const auto& pipe : node.pipes()) holders.emplace(node.name(), pipe.holder());
    }
    EXPECT_EQ(holders,
              (std::multimap<std::string, std::string>{{"a", a_session}, {"b", b_session}}))
        << nodes.DebugString();
}

TEST_F(TimeEdges, AWindowThatPassesWhileTheServerIsDownLeavesNothingBehind) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const auto start = ahead();
    const auto end = start + seconds(1);
    const json made = reservation(a, {{"pipes", 2}}, start, end);
    const std::string b_session = open(b, "2D-2");
    EXPECT_EQ(session(b, b_session).value("until", ""), rfc3339(start));
    kill_server();
    std::this_thread::sleep_until(end + milliseconds(500));
    start_server_for_agents();

    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup))
        << server_->log();
    const auto resumed = session(b, b_session);
    EXPECT_FALSE(resumed.contains("until")) << resumed.dump();
    EXPECT_EQ(resumed["nodes"].size(), 2u);
    const auto listed = json::parse(send(a, "GET", "/v1/reservations").body);
    EXPECT_TRUE(listed.value("reservations", json::array()).empty()) << listed.dump();
}

}  // namespace
}  // namespace tessera::integration
