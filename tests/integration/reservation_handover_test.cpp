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

#include "process.hpp"
#include "recovery_client.hpp"
#include "session_client.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"

namespace tessera::integration {
namespace {

using json = nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::system_clock;
using ::testing::HasSubstr;

// A reservation's window starts this far ahead, on a whole second: time
// enough for the other application's session to be running on its pipes.
constexpr std::chrono::seconds lead{4};

class Handover : public ::testing::Test {
protected:
    explicit Handover(std::vector<std::string> flags = {})
        : folder_(test_folder()), server_(folder_, with_tokens(std::move(flags))) {}

    // Agents a and b, one pipe each, a registered first so that placement
    // takes it first.
    void join_agents() {
        agents_.push_back(join(server_, folder_, "a"));
        ASSERT_TRUE(wait_until([&] { return alive(server_) == 1; }, startup)) << server_.log();
        agents_.push_back(join(server_, folder_, "b"));
        ASSERT_TRUE(wait_until([&] { return alive(server_) == 2; }, startup)) << server_.log();
    }

    // `method target` on the HTTP API with `key`.
    server::HttpResponse send(const std::string& key, const std::string& method,
                              const std::string& target, const std::string& body = {}) {
        server::HttpClient client("127.0.0.1", server_.port(), milliseconds(10000));
        client.set_bearer(key);
        return client.send(method, target, body);
    }

    std::string application(const std::string& name) {
        const auto created =
            send(admin_token, "POST", "/v1/applications", json{{"name", name}}.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        return json::parse(created.body).value("api_key", "");
    }

    // A running continuous session of `key`'s application; its id.
    std::string open(const std::string& key, const std::string& config,
                     const std::string& reservation = {}) {
        json body{{"config", config},
                  {"scene", "sphere"},
                  {"width", 160},
                  {"height", 128},
                  {"continuous", true}};
        if (!reservation.empty()) body["reservation"] = reservation;
        const auto created = send(key, "POST", "/v1/sessions", body.dump());
        EXPECT_EQ(created.status, 201) << created.body << server_.log();
        const std::string id = json::parse(created.body).value("id", "");
        EXPECT_TRUE(wait_until([&] { return state(key, id) == "running"; }, startup))
            << server_.log();
        return id;
    }

    json session(const std::string& key, const std::string& id) {
        const auto got = send(key, "GET", "/v1/sessions/" + id);
        return got.status == 200 ? json::parse(got.body) : json::object();
    }
    std::string state(const std::string& key, const std::string& id) {
        return session(key, id).value("state", "");
    }

    // A reservation of `key`'s application from `start` for an hour: its id.
    std::string reserve(const std::string& key, json what, system_clock::time_point start) {
        return reservation(key, std::move(what), start).value("id", "");
    }
    // The same, the reservation as its creation answers it.
    json reservation(const std::string& key, json what, system_clock::time_point start) {
        what["start"] = rfc3339(start);
        what["end"] = rfc3339(start + std::chrono::hours(1));
        const auto created = send(key, "POST", "/v1/reservations", what.dump());
        EXPECT_EQ(created.status, 201) << created.body;
        return created.status == 201 ? json::parse(created.body) : json::object();
    }

    static std::string rfc3339(system_clock::time_point time) {
        return fmt::format("{:%FT%TZ}", std::chrono::floor<std::chrono::seconds>(time));
    }

    static system_clock::time_point ahead() {
        return std::chrono::ceil<std::chrono::seconds>(system_clock::now() + lead);
    }

    std::filesystem::path folder_;
    TestServer server_;
    std::vector<std::unique_ptr<Process>> agents_;
};

TEST_F(Handover, AtTheStartASessionOnTheReservedPipeMovesToAFreeOneAndTheOwnerRunsThere) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(server_, b_session), "a");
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
    EXPECT_EQ(holder_of(server_, a_session), "a");
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "running"; }, startup));
    EXPECT_EQ(holder_of(server_, b_session), "b") << "placed again on the free pipe";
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

TEST_F(Handover, WithoutAFreePipeTheSessionIsEndedSayingWhichReservationTookItsPipes) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const auto start = ahead();
    const std::string reservation = reserve(a, {{"pipes", 1}}, start);
    // Opened after the reservation: the answer says when its pipes are due.
    const auto created = send(b, "POST", "/v1/sessions",
                              json{{"config", "2D-2"},
                                   {"scene", "sphere"},
                                   {"width", 160},
                                   {"height", 128},
                                   {"continuous", true}}
                                  .dump());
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

TEST_F(Handover, ASessionThatWouldHandItsPipesOverTooSoonIsRefusedWhenItSaysSo) {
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

class HandoverEnd : public Handover {
protected:
    HandoverEnd() : Handover({"--reservation-handover", "end"}) {}
};

TEST_F(HandoverEnd, UnderTheEndPolicyTheSessionEndsThoughAPipeIsFree) {
    join_agents();
    const std::string a = application("a-lab"), b = application("b-lab");
    const std::string b_session = open(b, "1-window");
    ASSERT_EQ(holder_of(server_, b_session), "a");
    const auto start = ahead();
    reserve(a, {{"pipe_ids", {"a/0"}}}, start);
    std::this_thread::sleep_until(start);
    // The tick hands the pipes over within a second of the start.
    ASSERT_TRUE(wait_until([&] { return state(b, b_session) == "failed"; }, milliseconds(5000)))
        << server_.log();
    EXPECT_THAT(session(b, b_session).value("error", ""), HasSubstr("--reservation-handover end"));
    EXPECT_EQ(holder_of(server_, b_session), "");
}

}  // namespace
}  // namespace tessera::integration
