// Reservations that lend, end to end: while application A's reservation
// leaves pipes idle, application B's sessions run there. Lent until
// needed, A's next session takes them back at once, and B's session is
// placed again elsewhere or ended naming the reservation; lent never mind,
// B keeps them and A takes only what is idle. Nobody is displaced for a
// session that would not be placed anyway.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>

#include "reservation_fixture.hpp"

namespace tessera::integration {
namespace {

using json = nlohmann::json;
using std::chrono::system_clock;
using ::testing::HasSubstr;

using Lending = ReservationFixture;

// From now, as the server sees it: a start in the past is now.
system_clock::time_point now() {
    return std::chrono::floor<std::chrono::seconds>(system_clock::now());
}

TEST_F(Lending, UntilNeededTheOwnersSessionTakesThePipeBackAndTheBorrowerMoves) {
    join_agents({"a", "b", "c"});
    const std::string a = application("a-lab"), b = application("b-lab"), c = application("c-lab");
    const std::string b_session = open(b, "1-window");
    const std::string c_session = open(c, "2D-2");
    ASSERT_EQ(holder_of(*server_, b_session), "a");
    const json made = reservation(a, {{"pipe_ids", {"a/0"}}, {"lend", "LEND_UNTIL_NEEDED"}}, now());
    const std::string reservation = made.value("id", "");
    EXPECT_EQ(made.value("lend", ""), "LEND_UNTIL_NEEDED") << made.dump();
    EXPECT_EQ(made.value("state", ""), "active");
    EXPECT_TRUE(made.value("guaranteed", false)) << made.dump();
    EXPECT_EQ(made.value("displaces", 0), 0) << "a reservation that lends displaces nobody";

    // Idle, the reserved pipe stays with the borrower, which knows it.
    const auto borrowing = session(b, b_session);
    EXPECT_EQ(borrowing.value("state", ""), "running");
    EXPECT_EQ(borrowing.value("borrowed_from", ""), reservation) << borrowing.dump();
    EXPECT_FALSE(borrowing.contains("until")) << "lent until needed: no time is known";
    const auto listed = json::parse(send(a, "GET", "/v1/reservations").body);
    EXPECT_EQ(listed["reservations"][0].value("lent", 0), 1) << listed.dump();

    ASSERT_EQ(send(c, "DELETE", "/v1/sessions/" + c_session).status, 200);
    // Asked for, the pipe is the owner's within 2 s; the borrower moves to
    // a pipe that C left free.
    const auto asked = system_clock::now();
    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_LT(system_clock::now() - asked, std::chrono::seconds(2));
    EXPECT_EQ(holder_of(*server_, a_session), "a");
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup));
    EXPECT_NE(holder_of(*server_, b_session), "a");
    const auto moved = session(b, b_session);
    EXPECT_EQ(moved.value("borrowed_from", ""), "") << moved.dump();
    const auto events = moved["events"];
    ASSERT_GE(events.size(), 1u) << events.dump();
    EXPECT_EQ(events[0].value("kind", ""), "SESSION_EVENT_KIND_REPLACED");
    EXPECT_THAT(events[0].value("detail", ""),
                HasSubstr("its pipes handed over to reservation " + reservation));
}

TEST_F(Lending, UntilNeededWithoutAnotherPipeTheBorrowerEndsNamingTheReservation) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string reservation =
        reserve(a, {{"pipes", 1}, {"lend", "LEND_UNTIL_NEEDED"}}, now());
    // A count of pipes lent: B's session takes both.
    const std::string b_session = open(b, "2D-2");
    EXPECT_EQ(session(b, b_session).value("borrowed_from", ""), reservation);

    const auto asked = system_clock::now();
    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_LT(system_clock::now() - asked, std::chrono::seconds(2));
    const auto ended = session(b, b_session);
    EXPECT_EQ(ended.value("state", ""), "failed");
    EXPECT_THAT(ended.value("error", ""), HasSubstr("preempted by reservation " + reservation));
    EXPECT_THAT(ended.value("error", ""), HasSubstr("taken back at"));
    EXPECT_THAT(ended.value("error", ""), HasSubstr("no other pipes to place it on"));
    EXPECT_EQ(state(a, a_session), "running");
}

TEST_F(Lending, NeverMindTheBorrowerKeepsThePipesAndTheOwnerTakesOnlyWhatIsIdle) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string reservation = reserve(a, {{"pipes", 1}, {"lend", "LEND_NEVER_MIND"}}, now());
    const std::string b_session = open(b, "2D-2");
    EXPECT_EQ(session(b, b_session).value("borrowed_from", ""), reservation);

    const auto refused = create(a, "1-window", reservation);
    EXPECT_NE(refused.status, 201) << refused.body;
    EXPECT_EQ(state(b, b_session), "running");
    EXPECT_TRUE(session(b, b_session)["events"].empty()) << "the borrower was not disturbed";
}

TEST_F(Lending, NobodyIsDisplacedForASessionTheReservationCannotHoldAnyway) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string reservation =
        reserve(a, {{"pipe_ids", {"a/0"}}, {"lend", "LEND_UNTIL_NEEDED"}}, now());
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(*server_, b_session), "a");
    // Two windows on a reservation of one pipe: never placed, so the
    // borrower stays.
    const auto refused = create(a, "2D-2", reservation);
    EXPECT_NE(refused.status, 201) << refused.body;
    EXPECT_EQ(state(b, b_session), "running");
    EXPECT_EQ(holder_of(*server_, b_session), "a");
    EXPECT_TRUE(session(b, b_session)["events"].empty()) << session(b, b_session).dump();
}

TEST_F(Lending, WhatLendsIsKeptAcrossARestart) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string reservation =
        reserve(a, {{"pipes", 1}, {"lend", "LEND_UNTIL_NEEDED"}}, now());
    kill_server();
    start_server_for_agents();
    const auto listed = json::parse(send(a, "GET", "/v1/reservations").body);
    ASSERT_EQ(listed["reservations"].size(), 1u) << listed.dump();
    EXPECT_EQ(listed["reservations"][0].value("lend", ""), "LEND_UNTIL_NEEDED");
    const std::string b_session = open(b, "2D-2");
    EXPECT_EQ(session(b, b_session).value("borrowed_from", ""), reservation);
}

}  // namespace
}  // namespace tessera::integration
