// A session through a lost agent (session_recovery.cpp: lost, replace,
// degrade, events): the frames under way dropped and none published half
// composited, the frame numbers going on, the on-demand frames asked for
// still coming, and the events that say so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "session_fixture.hpp"
#include "tessera/core/degrade.hpp"
#include "tessera/server/session.hpp"

namespace tessera::server {
namespace {

using ::testing::HasSubstr;
using namespace fixture;

const WallTime at{std::chrono::seconds(1800000000)};

// The placement of `config` on agents named `ids`.
Placement placed_on(const Session& session, const std::vector<std::string>& ids) {
    std::vector<Agent> inventory;
    for (const auto& id : ids) inventory.push_back(agent(id));
    return place(session.config(), inventory);
}

std::vector<v1::SessionEventKind> kinds(const Session& session) {
    std::vector<v1::SessionEventKind> out;
    for (const auto& event : session.events()) out.push_back(event.kind());
    return out;
}

TEST(SessionRecovery, PlacedAgainItStartsOverOnTheNewAgentsAndItsFramesGoOn) {
    Session session = make_session("2D-2.eqc", 1, true, 2);
    start_all(session);
    session.issue(TimePoint{});  // frame 0, done
    session.report("a0", report_of(0, "a0"), TimePoint{});
    session.report("a1", report_of(0, "a1"), TimePoint{});
    session.issue(TimePoint{});  // frame 1, under way when a1 goes
    ASSERT_EQ(session.frames_under_way(), 1u);

    session.lost("name-a1", "agent 'name-a1' (a1) lost", at);
    session.replace("name-a1", placed_on(session, {"a0", "a2"}), at);
    EXPECT_EQ(session.state(), v1::SESSION_STATE_STARTING);
    EXPECT_EQ(session.frames_under_way(), 0u) << "frame 1 is dropped";
    EXPECT_EQ(session.agents(), (std::vector<std::string>{"a0", "a2"}));
    EXPECT_EQ(session.channel_agents().at("channel2"), "a2");
    EXPECT_FALSE(session.wants_frame(TimePoint{}))
        << "no frame before the new render clients are ready";
    EXPECT_THROW(session.report("a1", report_of(1, "a1"), TimePoint{}), std::invalid_argument)
        << "a report of the dropped frame counts no more";

    EXPECT_FALSE(session.started("a0", started_at("tcp://inbox-a0-again")));
    EXPECT_TRUE(session.started("a2", started_at("tcp://inbox-a2")));
    EXPECT_EQ(session.state(), v1::SESSION_STATE_RUNNING);
    EXPECT_EQ(session.peers().channel_inboxes().at("channel2"), "tcp://inbox-a2");
    const auto tasks = session.issue(TimePoint{});
    ASSERT_TRUE(tasks.count("a2"));
    EXPECT_EQ(tasks.at("a2").plan().frame(), 2u) << "frame numbers never go back";
    EXPECT_EQ(kinds(session),
              (std::vector{v1::SESSION_EVENT_KIND_AGENT_LOST, v1::SESSION_EVENT_KIND_REPLACED,
                           v1::SESSION_EVENT_KIND_RESUMED}));
    EXPECT_EQ(session.events()[0].node(), "name-a1");
    EXPECT_EQ(session.events()[0].frame(), 2u) << "the first frame not yet issued";
    EXPECT_EQ(session.events()[0].time().seconds(), 1800000000);
    EXPECT_THAT(session.events()[1].detail(), HasSubstr("'name-a2' pipe 0"));
    EXPECT_EQ(session.info().events_size(), 3);
}

TEST(SessionRecovery, AnOnDemandFrameDroppedIsRenderedOnceRunningAgain) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    session.issue(TimePoint{});  // the first frame, which somebody waits for
    EXPECT_FALSE(session.wants_frame(TimePoint{}));
    session.replace("name-a0", placed_on(session, {"a1"}), at);
    session.started("a1", started_at("tcp://inbox-a1"));
    EXPECT_TRUE(session.wants_frame(TimePoint{}));
    session.issue(TimePoint{});
    EXPECT_FALSE(session.wants_frame(TimePoint{})) << "asked again once, not more";
}

TEST(SessionRecovery, AResumedSessionNumbersItsFramesPastWhatWasReserved) {
    SessionSetup setup = setup_of("1-window.eqc", 1, false);
    setup.first_frame = 1024;
    Session resumed("s1", setup, place(setup.config.configs.front(), {agent("a0")}));
    EXPECT_EQ(resumed.frames_reserved(), 1024u) << "nothing reserved past it yet";
    start_all(resumed);
    EXPECT_EQ(resumed.issue(TimePoint{}).at("a0").plan().frame(), 1024u);
    EXPECT_EQ(resumed.next_frame(), 1025u);
}

TEST(SessionRecovery, DegradedItPlansTheCompoundWithoutTheLostNodeAndItsCameraStays) {
    Session session = make_session("DB-3-ds.eqc", 1, true, 3);
    start_all(session);
    const core::Camera moved{{0, 1, 3}, {0, 0, 0}, {0, 1, 0}};
    session.set_camera(moved, TimePoint{});
    session.issue(TimePoint{});  // frame 0, under way when node3's agent goes
    const core::Degraded degraded = core::degrade(session.config(), {"node3"});
    SessionSetup setup = setup_of("DB-3-ds.eqc", 1, true);
    setup.config.configs.front() = degraded.config;
    session.lost("name-a2", "agent 'name-a2' (a2) lost", at);
    std::vector<Agent> inventory{agent("a0"), agent("a1")};
    session.degrade("name-a2", setup, place(degraded.config, inventory), degraded.changes, at);
    EXPECT_EQ(session.state(), v1::SESSION_STATE_STARTING);
    EXPECT_EQ(session.frames_under_way(), 0u) << "frame 0 is dropped";
    EXPECT_EQ(session.agents(), (std::vector<std::string>{"a0", "a1"}));
    EXPECT_EQ(session.camera().position, moved.position) << "not the request's camera";
    start_all(session);
    const auto tasks = session.issue(TimePoint{});
    ASSERT_EQ(tasks.size(), 2u);
    EXPECT_EQ(tasks.at("a0").plan().frame(), 1u) << "frame numbers never go back";
    // The two channels left draw the two halves of the data.
    std::vector<std::pair<double, double>> ranges;
    for (const auto& [id, frame] : tasks) {
        for (const auto& channel : frame.plan().channels()) {
            for (const auto& task : channel.tasks()) {
                if (task.kind() == v1::TASK_DRAW) {
                    ranges.emplace_back(task.range().start(), task.range().end());
                }
            }
        }
    }
    std::sort(ranges.begin(), ranges.end());
    EXPECT_EQ(ranges, (std::vector<std::pair<double, double>>{{0, .5}, {.5, 1}}));
    EXPECT_EQ(kinds(session),
              (std::vector{v1::SESSION_EVENT_KIND_AGENT_LOST, v1::SESSION_EVENT_KIND_DEGRADED,
                           v1::SESSION_EVENT_KIND_RESUMED}));
    EXPECT_THAT(session.events()[1].detail(), HasSubstr("ranges [0 0.5], [0.5 1]"));
    EXPECT_THAT(session.events()[1].detail(), HasSubstr("'name-a1' pipe 0"));
}

TEST(SessionRecovery, AFrameIsOverdueOnlyPastTheTimeoutAndNamesTheAgentsThatDidNotReport) {
    using std::chrono::milliseconds;
    Session session = make_session("2D-2.eqc", 1, true, 2);
    const milliseconds timeout{2000};
    EXPECT_FALSE(session.overdue(TimePoint{} + milliseconds(5000), timeout))
        << "starting: nothing is under way";
    start_all(session);
    session.issue(TimePoint{});  // frame 0
    session.report("a0", report_of(0, "a0"), TimePoint{});
    EXPECT_FALSE(session.overdue(TimePoint{} + timeout, timeout)) << "at the timeout, not past it";
    const auto overdue = session.overdue(TimePoint{} + timeout + milliseconds(1), timeout);
    ASSERT_TRUE(overdue);
    EXPECT_EQ(overdue->frame, 0u);
    EXPECT_EQ(overdue->silent, (std::vector<std::string>{"a1"}));
    session.report("a1", report_of(0, "a1"), TimePoint{});
    EXPECT_FALSE(session.overdue(TimePoint{} + milliseconds(60000), timeout)) << "frame 0 is done";
}

TEST(SessionRecovery, AnEndedSessionIsNotPlacedAgain) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    session.fail("scene did not load");
    EXPECT_THROW(session.replace("name-a0", placed_on(session, {"a1"}), at), std::logic_error);
    EXPECT_EQ(session.state(), v1::SESSION_STATE_FAILED);
}

TEST(SessionRecovery, ItKeepsItsLastEventsOnly) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    for (std::size_t i = 0; i < Session::max_events + 5; ++i) {
        session.lost("agent-" + std::to_string(i), "lost", at);
    }
    ASSERT_EQ(session.events().size(), Session::max_events);
    EXPECT_EQ(session.events().front().node(), "agent-5");
    EXPECT_EQ(session.events().back().node(), "agent-" + std::to_string(Session::max_events + 4));
}

}  // namespace
}  // namespace tessera::server
