// Reservations that hold, end to end: a real server, agents joined by hand
// (synthetic backend), two applications. Application B's session runs on
// pipes that application A's reservation keeps from a moment on; at that
// moment B's session is placed again on another pipe where one is free,
// or, where none is (or the server's policy says end), ended saying which
// reservation took its pipes; A's session on the reservation runs from its
// first second.
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "reservation_fixture.hpp"

namespace tessera::integration {
namespace {

using json = nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::system_clock;
using ::testing::HasSubstr;

using Reservations = ReservationFixture;

TEST_F(Reservations, AtTheStartASessionOnTheReservedPipeMovesToAFreeOneAndTheOwnerRunsThere) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(*server_, b_session), "a");
    EXPECT_FALSE(session(b, b_session).contains("until")) << "no reservation needs its pipe yet";
    const auto start = ahead();
    const json made = reservation(a, {{"pipe_ids", {"a/0"}}}, start);
    const std::string reservation = made.value("id", "");
    EXPECT_EQ(made.value("displaces", 0), 1) << made.dump();
    // B's session knows its deadline from then on.
    EXPECT_EQ(session(b, b_session).value("until", ""), rfc3339(start));
    std::this_thread::sleep_until(start);

    // The owner's session on its reservation is admitted from the first
    // second, on its pipe.
    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_LT(system_clock::now() - start, std::chrono::seconds(2))
        << "the owner's session runs within 2 s of the start";
    EXPECT_EQ(holder_of(*server_, a_session), "a");
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup));
    EXPECT_EQ(holder_of(*server_, b_session), "b") << "placed again on the free pipe";
    EXPECT_FALSE(session(b, b_session).contains("until")) << "its new pipe is due to no one";
    // Warned (the default warning, 30 s, is longer than the lead), then
    // placed again.
    const auto events = session(b, b_session)["events"];
    ASSERT_GE(events.size(), 2u) << events.dump();
    EXPECT_EQ(events[0].value("kind", ""), "SESSION_EVENT_KIND_HANDOVER_DUE");
    EXPECT_THAT(events[0].value("detail", ""),
                HasSubstr("its pipes go to a reservation at " + rfc3339(start)));
    EXPECT_EQ(events[1].value("kind", ""), "SESSION_EVENT_KIND_REPLACED");
    EXPECT_THAT(events[1].value("detail", ""),
                HasSubstr("its pipes handed over to reservation " + reservation));
}

TEST_F(Reservations, WithoutAFreePipeTheSessionIsEndedSayingWhichReservationTookItsPipes) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const auto start = ahead();
    const std::string reservation = reserve(a, {{"pipes", 1}}, start);
    // Opened after the reservation: the answer says when its pipes are due.
    const auto created = create(b, "2D-2");
    ASSERT_EQ(created.status, 201) << created.body;
    EXPECT_EQ(json::parse(created.body).value("until", ""), rfc3339(start)) << created.body;
    const std::string b_session = json::parse(created.body).value("id", "");
    std::this_thread::sleep_until(start);

    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_LT(system_clock::now() - start, std::chrono::seconds(2));
    const auto ended = session(b, b_session);
    EXPECT_EQ(ended.value("state", ""), "failed");
    EXPECT_THAT(ended.value("error", ""),
                HasSubstr(fmt::format("preempted by reservation {} at {:%FT%TZ}", reservation,
                                      std::chrono::floor<std::chrono::seconds>(start))));
    EXPECT_THAT(ended.value("error", ""), HasSubstr("no other pipes to place it on"));
    EXPECT_EQ(state(a, a_session), "running");
}

TEST_F(Reservations, WithoutAFreePipeASessionOfSeveralNodesGoesOnWithoutTheOnesOnTheReservedPipe) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "2D-2");
    const auto start = ahead();
    const std::string reservation = reserve(a, {{"pipe_ids", {"a/0"}}}, start);
    std::this_thread::sleep_until(start);

    const std::string a_session = open(a, "1-window", reservation);
    EXPECT_LT(system_clock::now() - start, std::chrono::seconds(2));
    EXPECT_EQ(holder_of(*server_, a_session), "a");
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup))
        << server_->log();
    const auto degraded = session(b, b_session);
    EXPECT_EQ(degraded["nodes"].size(), 1u) << degraded.dump();
    EXPECT_EQ(holder_of(*server_, b_session), "b");
    bool said = false;
    for (const auto& event : degraded["events"]) {
        said = said || (event.value("kind", "") == "SESSION_EVENT_KIND_DEGRADED" &&
                        event.value("detail", "")
                                .find("its pipes handed over to reservation " + reservation) !=
                            std::string::npos);
    }
    EXPECT_TRUE(said) << degraded["events"].dump();
}

TEST_F(Reservations, ASessionThatWouldHandItsPipesOverTooSoonIsRefusedWhenItSaysSo) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const auto start = ahead();
    reserve(a, {{"pipes", 2}}, start);
    json body{{"config", "1-window"},
              {"scene", "sphere"},
              {"width", 160},
              {"height", 128},
              {"require_until_after", rfc3339(start + std::chrono::minutes(10))}};
    const auto refused = send(b, "POST", "/v1/sessions", body.dump());
    EXPECT_EQ(refused.status, 409) << refused.body;
    EXPECT_THAT(refused.body,
                HasSubstr("its pipes would go to a reservation at " + rfc3339(start)));
    // A deadline after the one it asks for is fine.
    body["require_until_after"] = rfc3339(start - std::chrono::seconds(1));
    const auto opened = send(b, "POST", "/v1/sessions", body.dump());
    EXPECT_EQ(opened.status, 201) << opened.body;
    EXPECT_EQ(json::parse(opened.body).value("until", ""), rfc3339(start));
}

class ReservationsEnd : public ReservationFixture {
protected:
    ReservationsEnd() : ReservationFixture({"--reservation-handover", "end"}) {}
};

TEST_F(ReservationsEnd, UnderTheEndPolicyTheSessionEndsThoughAPipeIsFree) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(*server_, b_session), "a");
    const auto start = ahead();
    reserve(a, {{"pipe_ids", {"a/0"}}}, start);
    std::this_thread::sleep_until(start);
    // The tick hands the pipes over within a second of the start.
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "failed"; }, milliseconds(5000)))
        << server_->log();
    EXPECT_THAT(session(b, b_session).value("error", ""), HasSubstr("--reservation-handover end"));
    EXPECT_EQ(holder_of(*server_, b_session), "");
}

}  // namespace
}  // namespace tessera::integration
