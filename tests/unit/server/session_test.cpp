// The session's rules as a pure state machine: start, frames within the
// latency window, reports, final images, swap barriers, failure.
#include "tessera/server/session.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "session_fixture.hpp"
#include "tessera/core/frame_plan_proto.hpp"

namespace tessera::server {
namespace {

using ::testing::HasSubstr;
using namespace fixture;

TEST(Session, RunsOnceEveryRenderClientStartedAndTellsEachWhereEveryChannelIs) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    ASSERT_EQ(session.agents().size(), 2u);
    EXPECT_EQ(session.state(), v1::SESSION_STATE_STARTING);
    EXPECT_FALSE(session.wants_frame(TimePoint{}))
        << "no frame before the render clients are ready";
    EXPECT_FALSE(session.started("a0", started_at("tcp://inbox-a0", "ipc:///run/a0", "host-a")));
    EXPECT_TRUE(session.started("a1", started_at("tcp://inbox-a1")));
    EXPECT_EQ(session.state(), v1::SESSION_STATE_RUNNING);
    const auto peers = session.peers();
    EXPECT_EQ(peers.channel_inboxes().at("channel1"), "tcp://inbox-a0");
    EXPECT_EQ(peers.channel_inboxes().at("channel2"), "tcp://inbox-a1");
    // Only a client that has a local inbox is offered one, with its host.
    EXPECT_EQ(peers.channel_local_inboxes().at("channel1"), "ipc:///run/a0");
    EXPECT_EQ(peers.channel_hosts().at("channel1"), "host-a");
    EXPECT_FALSE(peers.channel_local_inboxes().contains("channel2"));
    EXPECT_FALSE(peers.channel_hosts().contains("channel2"));
    EXPECT_THROW(session.started("stranger", started_at("tcp://x")), std::invalid_argument);
}

TEST(Session, RefusesARenderClientThatStartedWithoutAnInbox) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    EXPECT_THROW(session.started("a0", started_at("")), std::invalid_argument);
    EXPECT_EQ(session.state(), v1::SESSION_STATE_STARTING);
}

TEST(Session, StartMessageCarriesTheStaticDataAndOnlyThatAgentsPipes) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    const auto start = session.start_message("a1", "tcp://server:1");
    EXPECT_EQ(start.session_id(), "s1");
    EXPECT_EQ(start.report_endpoint(), "tcp://server:1");
    EXPECT_THAT(start.config_text(), HasSubstr("channel2"));
    EXPECT_EQ(start.color_codec(), "lz4") << "the default: lossless and fast";
    EXPECT_EQ(start.depth_codec(), "raw");
    ASSERT_EQ(start.pipes_size(), 1);
    EXPECT_EQ(start.pipes(0).node(), "node2");
}

TEST(Session, EachAgentGetsOnlyTheTasksOfItsChannelsWithTheirConsumers) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    start_all(session);
    ASSERT_TRUE(session.wants_frame(TimePoint{}));
    auto tasks = session.issue(TimePoint{});
    ASSERT_EQ(tasks.size(), 2u);
    core::Consumers consumers;
    const auto remote = core::from_proto(tasks.at("a1").plan(), &consumers);
    ASSERT_EQ(remote.channels.size(), 1u);
    EXPECT_EQ(remote.channels[0].channel, "channel2");
    ASSERT_EQ(consumers.size(), 1u) << "channel2 reads back one tile";
    EXPECT_EQ(consumers.begin()->second, std::vector<std::string>{"channel1"});
    EXPECT_EQ(core::from_proto(tasks.at("a0").plan()).channels[0].channel, "channel1");
}

TEST(Session, OnDemandSessionRendersOneFrameThenWaitsForARequest) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    session.issue(TimePoint{});
    EXPECT_FALSE(session.wants_frame(TimePoint{})) << "nothing changed, nothing asked for";
    session.request_frames(2);
    EXPECT_TRUE(session.wants_frame(TimePoint{}));
}

TEST(Session, LatencyBoundsTheFramesUnderWay) {
    for (std::uint32_t latency : {0u, 1u, 2u}) {
        Session session = make_session("1-window.eqc", latency, true, 1);
        start_all(session);
        std::uint32_t sent = 0;
        while (session.wants_frame(TimePoint{})) {
            session.issue(TimePoint{});
            ++sent;
        }
        EXPECT_EQ(sent, latency + 1) << "latency " << latency;
        EXPECT_EQ(session.report("a0", report_of(0, "a0"), TimePoint{}), 0u);
        EXPECT_TRUE(session.wants_frame(TimePoint{})) << "a finished frame makes room for the next";
    }
}

// Frames a session issues now, as the control loop's pump does.
std::uint32_t issue_all(Session& session) {
    std::uint32_t sent = 0;
    for (; session.wants_frame(TimePoint{}); ++sent) session.issue(TimePoint{});
    return sent;
}

TEST(Session, AWatchedContinuousSessionRendersOneFramePastWhatItsViewersTook) {
    Session session = make_session("1-window.eqc", 2, true, 1);
    start_all(session);
    session.watched("jpeg:90", 1, 0);
    // Frame 1 for the viewer's next request, frame 2 not before it asks.
    EXPECT_EQ(issue_all(session), 2u) << "frames 0 and 1; latency 2 would allow 3";
    session.watched("jpeg:90", 1, 1);
    EXPECT_EQ(issue_all(session), 1u) << "frame 2, one past the frame taken";
    EXPECT_EQ(session.report("a0", report_of(0, "a0"), TimePoint{}), 0u);
    EXPECT_EQ(issue_all(session), 0u) << "room under the latency, but no viewer took frame 2";
    // The last viewer gone, it renders back to back again.
    session.watched("jpeg:90", 0, 1);
    EXPECT_EQ(session.report("a0", report_of(1, "a0"), TimePoint{}), 1u);
    EXPECT_EQ(issue_all(session), 2u) << "frame 2 under way, two more as the latency allows";
}

TEST(Session, AnOnDemandSessionIsNotPacedByItsViewers) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    session.watched("png", 3, 0);
    EXPECT_EQ(issue_all(session), 1u) << "its first frame";
    EXPECT_EQ(issue_all(session), 0u) << "nothing asked for, nothing rendered";
}

TEST(Session, AFrameIsDoneWhenEveryRenderClientReportedIt) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    start_all(session);
    session.issue(TimePoint{});
    EXPECT_EQ(session.report("a0", report_of(0, "a0"), TimePoint{}), std::nullopt);
    EXPECT_THROW(session.report("a0", report_of(0, "a0"), TimePoint{}), std::invalid_argument)
        << "a client reports a frame once";
    EXPECT_EQ(session.report("a1", report_of(0, "a1"), TimePoint{}), 0u);
    EXPECT_EQ(session.frames_done(), 1u);
    EXPECT_THROW(session.report("a1", report_of(7, "a1"), TimePoint{}), std::invalid_argument);
}

TEST(Session, AFramesStatisticsSayWhereEachChannelsPixelsLand) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    start_all(session);
    session.issue(TimePoint{});
    session.report("a0", report_of(0, "a0"), TimePoint{});
    session.report("a1", report_of(0, "a1"), TimePoint{});
    ASSERT_EQ(session.history().size(), 1u);
    const auto& shares = session.history().back().shares();
    ASSERT_EQ(shares.size(), 2);
    // Two halves side by side of the one destination, the whole range each.
    long long area = 0;
    for (const auto& share : shares) {
        EXPECT_EQ(share.destination(), 0u);
        EXPECT_EQ(share.range().start(), 0);
        EXPECT_EQ(share.range().end(), 1);
        EXPECT_EQ(share.eye(), v1::EYE_CYCLOP);
        area += static_cast<long long>(share.viewport().w()) * share.viewport().h();
    }
    EXPECT_NE(shares[0].channel(), shares[1].channel());
    EXPECT_EQ(shares[0].viewport().y(), shares[1].viewport().y());
    EXPECT_NE(shares[0].viewport().x(), shares[1].viewport().x());
    EXPECT_GT(area, 0);
}

v1::TaskReport* add_task(v1::FrameReport& report, const std::string& channel,
                         const std::string& kind, double seconds) {
    auto* t = report.add_tasks();
    t->set_channel(channel);
    t->set_kind(kind);
    t->set_seconds(seconds);
    return t;
}

TEST(Session, AFramesStatisticsKeepEachChannelsStagesAndTheBusiestOfEach) {
    Session session = make_session("2D-2.eqc", 1, false, 2);
    start_all(session);
    session.issue(TimePoint{});
    // Binary fractions: the sums below are exact.
    v1::FrameReport a0 = report_of(0, "a0");
    add_task(a0, "channel1", "draw", 0.5);
    add_task(a0, "channel1", "readback", 0.25)->set_compress_seconds(0.125);
    add_task(a0, "channel1", "assemble", 0.0625)->set_wait_seconds(0.375);
    v1::FrameReport a1 = report_of(0, "a1");
    add_task(a1, "channel2", "draw", 0.75);
    auto* readback = add_task(a1, "channel2", "readback", 0.125);
    readback->set_compress_seconds(0.25);
    readback->set_bytes_sent(1000);
    session.report("a0", a0, TimePoint{});
    session.report("a1", a1, TimePoint{});
    const auto& frame = session.history().back();
    const auto& one = frame.channels().at("channel1");
    EXPECT_EQ(one.stages().at("draw"), 0.5);
    EXPECT_EQ(one.stages().at("readback"), 0.25);
    EXPECT_EQ(one.stages().at("compress"), 0.125);
    EXPECT_EQ(one.stages().at("assemble"), 0.0625);
    EXPECT_EQ(one.stages().at("wait"), 0.375);
    EXPECT_EQ(one.bytes(), 0u);
    const auto& two = frame.channels().at("channel2");
    EXPECT_EQ(two.stages().at("draw"), 0.75);
    EXPECT_EQ(two.stages().count("assemble"), 0u) << "channel2 assembled nothing";
    EXPECT_EQ(two.bytes(), 1000u);
    EXPECT_EQ(frame.stages().at("draw"), 0.75);
    EXPECT_EQ(frame.stages().at("compress"), 0.25);
    EXPECT_EQ(frame.stages().at("wait"), 0.375);
    EXPECT_EQ(frame.bytes(), 1000u);
}

TEST(Session, AReportedErrorFailsTheSessionWithTheClientAndTheReason) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    session.issue(TimePoint{});
    auto failed = report_of(0, "a0");
    failed.set_error("GL went away");
    session.report("a0", failed, TimePoint{});
    EXPECT_EQ(session.state(), v1::SESSION_STATE_FAILED);
    EXPECT_EQ(session.error(), "frame 0 failed on 'name-a0': GL went away");
    EXPECT_FALSE(session.wants_frame(TimePoint{}));
}

TEST(Session, FinalImageIsPublishedWhenItArrivesAndMustHaveTheDestinationsSize) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    const auto plan = core::from_proto(session.issue(TimePoint{}).at("a0").plan());
    const auto size = plan.destinations.at(0).size;
    EXPECT_THROW(session.final_image(final_header(0, 0), final_of(0, size.w - 1, size.h)),
                 std::invalid_argument);
    EXPECT_THROW(session.final_image(final_header(0, 3), final_of(0, size.w, size.h)),
                 std::invalid_argument);
    session.final_image(final_header(0, 0), final_of(0, size.w, size.h));
    ASSERT_EQ(session.published().count(0), 1u);
    EXPECT_EQ(session.published().at(0).frame, 0u);
}

TEST(Session, ANewerFinalImageReplacesThePublishedOne) {
    Session session = make_session("1-window.eqc", 1, true, 1);
    start_all(session);
    const auto plan = core::from_proto(session.issue(TimePoint{}).at("a0").plan());
    const auto size = plan.destinations.at(0).size;
    session.issue(TimePoint{});
    session.final_image(final_header(0, 0), final_of(0, size.w, size.h));
    const auto first = session.published().at(0).image;
    session.final_image(final_header(1, 0), final_of(1, size.w, size.h));
    EXPECT_EQ(session.published().at(0).frame, 1u);
    EXPECT_NE(session.published().at(0).image, first) << "frame 1's image, not frame 0's";
}

TEST(Session, SwapBarrierHoldsItsChannelsFinalImagesUntilAllArrived) {
    // wall-2x2: four destination channels joined by one swap barrier.
    Session session = make_session("wall-2x2.eqc", 1, false, 4);
    start_all(session);
    const auto tasks = session.issue(TimePoint{});
    const auto plan = core::from_proto(tasks.begin()->second.plan());
    ASSERT_EQ(plan.destinations.size(), 4u);
    for (int d = 0; d < 3; ++d) {
        const auto& size = plan.destinations[std::size_t(d)].size;
        session.final_image(final_header(0, d), final_of(0, size.w, size.h));
        EXPECT_TRUE(session.published().empty()) << "held at the barrier after " << d + 1;
    }
    const auto& size = plan.destinations[3].size;
    session.final_image(final_header(0, 3), final_of(0, size.w, size.h));
    EXPECT_EQ(session.published().size(), 4u) << "all four swap together";
}

TEST(Session, ClosedSessionRendersNoMore) {
    Session session = make_session("1-window.eqc", 1, true, 1);
    start_all(session);
    session.close();
    EXPECT_EQ(session.state(), v1::SESSION_STATE_CLOSED);
    EXPECT_FALSE(session.wants_frame(TimePoint{}));
}

TEST(Session, NewCameraRendersOneFrameWithItOnDemand) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    // Every task's view matrix, in order.
    auto views = [](const std::map<std::string, v1::FrameTasks>& tasks) {
        std::vector<double> all;
        for (const auto& [agent, t] : tasks) {
            for (const auto& channel : t.plan().channels()) {
                for (const auto& task : channel.tasks()) {
                    all.insert(all.end(), task.view_matrix().begin(), task.view_matrix().end());
                }
            }
        }
        return all;
    };
    const auto before = views(session.issue(TimePoint{}));
    ASSERT_FALSE(session.wants_frame(TimePoint{}));
    const core::Camera moved{{2, 0, 0}, {0, 0, 0}, {0, 1, 0}};
    EXPECT_EQ(session.set_camera(moved, TimePoint{}), 1u)
        << "frame 0 is under way with the old camera";
    EXPECT_TRUE(session.wants_frame(TimePoint{}));
    const auto after = views(session.issue(TimePoint{}));
    ASSERT_FALSE(after.empty());
    EXPECT_NE(after, before);
    EXPECT_FALSE(session.wants_frame(TimePoint{})) << "one camera, one frame";
    EXPECT_EQ(session.camera().position.x, 2.0);
}

// An on-demand or continuous 1-window session of 64x48 windows drawn at
// half resolution while its camera moves, resting after 300 ms.
Session interactive_session(bool continuous, double orbit = 0) {
    SessionSetup setup;
    setup.request.set_config_name("1-window.eqc");
    setup.request.set_config_text(text_of("1-window.eqc"));
    setup.request.set_continuous(continuous);
    setup.request.set_orbit_degrees_per_frame(orbit);
    setup.request.set_width(64);
    setup.request.set_height(48);
    setup.request.mutable_interactive()->set_resolution_scale(0.5);
    setup.config = core::parse_config(setup.request.config_text(), "1-window.eqc");
    setup.camera = core::Camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}};
    // Room for every frame the tests issue without reporting them.
    setup.latency = 8;
    setup.resolution_scale = 0.5;
    setup.rest = std::chrono::milliseconds(300);
    Session session("s1", setup, place(setup.config.configs.front(), {agent("a0")}));
    start_all(session);
    return session;
}

// The plan of the one agent's frame: interactive or not, and its
// destination's size.
struct Planned {
    bool interactive;
    int width, height;
};
Planned planned(const std::map<std::string, v1::FrameTasks>& tasks) {
    const auto& plan = tasks.at("a0").plan();
    return {plan.interactive(), plan.destinations(0).size().w(), plan.destinations(0).size().h()};
}

TEST(Session, FramesWhileTheCameraMovesAreInteractiveAndARestAsksForOneStill) {
    Session session = interactive_session(false);
    const TimePoint t0{std::chrono::seconds(10)};
    const auto first = planned(session.issue(t0));
    EXPECT_FALSE(first.interactive) << "the camera has not moved yet";
    EXPECT_EQ(first.width, 64);
    EXPECT_FALSE(session.still_due());

    session.set_camera(core::Camera{{2, 0, 0}, {0, 0, 0}, {0, 1, 0}}, t0);
    const auto moving = planned(session.issue(t0 + std::chrono::milliseconds(5)));
    EXPECT_TRUE(moving.interactive);
    EXPECT_EQ(moving.width, 32) << "drawn at half resolution while moving";
    EXPECT_EQ(moving.height, 24);
    ASSERT_TRUE(session.still_due());
    EXPECT_EQ(*session.still_due(), t0 + std::chrono::milliseconds(300));

    // Too early: nothing asked for.
    session.rest(t0 + std::chrono::milliseconds(299));
    EXPECT_FALSE(session.wants_frame(TimePoint{}));
    session.rest(t0 + std::chrono::milliseconds(300));
    EXPECT_TRUE(session.wants_frame(TimePoint{})) << "the still";
    EXPECT_FALSE(session.still_due()) << "asked for once";
    const auto still = planned(session.issue(t0 + std::chrono::milliseconds(301)));
    EXPECT_FALSE(still.interactive);
    EXPECT_EQ(still.width, 64);
    EXPECT_EQ(still.height, 48);
    EXPECT_FALSE(session.wants_frame(TimePoint{})) << "one still";
    EXPECT_FALSE(session.still_due());
}

TEST(Session, AMoveBeforeTheRestPutsTheStillOff) {
    Session session = interactive_session(false);
    const TimePoint t0{std::chrono::seconds(10)};
    session.set_camera(core::Camera{{2, 0, 0}, {0, 0, 0}, {0, 1, 0}}, t0);
    EXPECT_TRUE(planned(session.issue(t0)).interactive);
    const TimePoint t1 = t0 + std::chrono::milliseconds(200);
    session.set_camera(core::Camera{{0, 2, 0}, {0, 0, 0}, {0, 0, 1}}, t1);
    ASSERT_TRUE(session.still_due());
    EXPECT_EQ(*session.still_due(), t1 + std::chrono::milliseconds(300));
}

TEST(Session, AnOrbitMovesTheCameraEveryFrameSoEveryFrameIsInteractive) {
    Session session = interactive_session(true, 1);
    const TimePoint t0{std::chrono::seconds(10)};
    for (int frame = 0; frame < 3; ++frame) {
        const auto p = planned(session.issue(t0 + std::chrono::seconds(frame)));
        EXPECT_TRUE(p.interactive) << frame;
        EXPECT_EQ(p.width, 32) << frame;
        EXPECT_FALSE(session.still_due()) << "an orbit never rests";
    }
}

TEST(Session, AContinuousSessionsFramesAfterTheRestAreAtFullQuality) {
    Session session = interactive_session(true);
    const TimePoint t0{std::chrono::seconds(10)};
    session.set_camera(core::Camera{{2, 0, 0}, {0, 0, 0}, {0, 1, 0}}, t0);
    EXPECT_TRUE(planned(session.issue(t0 + std::chrono::milliseconds(100))).interactive);
    EXPECT_FALSE(session.still_due()) << "its frames go on without asking";
    const auto after = planned(session.issue(t0 + std::chrono::milliseconds(300)));
    EXPECT_FALSE(after.interactive);
    EXPECT_EQ(after.width, 64);
}

TEST(Session, WithoutAnInteractiveQualityEveryFrameIsAtFullQuality) {
    Session session = make_session("1-window.eqc", 1, false, 1);
    start_all(session);
    const TimePoint t0{std::chrono::seconds(10)};
    session.set_camera(core::Camera{{2, 0, 0}, {0, 0, 0}, {0, 1, 0}}, t0);
    const auto tasks = session.issue(t0);
    EXPECT_FALSE(tasks.begin()->second.plan().interactive());
    EXPECT_FALSE(session.still_due());
}

// Camera moves are exact in these cases up to rounding of the sines and
// cosines of right angles (1e-12 is far above double's 1e-16 but far below
// anything visible).
constexpr double close = 1e-12;

TEST(Session, CameraAzimuthTurnsAboutTheViewUpThroughTheFocalPoint) {
    v1::SetCamera request;
    request.set_azimuth(90);
    const auto moved = moved_camera(core::Camera{{1, 0, 3}, {1, 0, 0}, {0, 1, 0}}, request);
    EXPECT_NEAR(moved.position.x, 4, close);
    EXPECT_NEAR(moved.position.y, 0, close);
    EXPECT_NEAR(moved.position.z, 0, close);
    EXPECT_EQ(moved.focal_point.x, 1);
}

TEST(Session, CameraElevationTiltsThePositionAndTheViewUpTogether) {
    v1::SetCamera request;
    request.set_elevation(90);
    const auto moved = moved_camera(core::Camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}}, request);
    EXPECT_NEAR(moved.position.y, 2, close);
    EXPECT_NEAR(moved.position.z, 0, close);
    EXPECT_NEAR(moved.view_up.y, 0, close);
    EXPECT_NEAR(moved.view_up.z, -1, close);
}

TEST(Session, CameraZoomDividesTheDistanceAndSetFieldsReplaceFirst) {
    v1::SetCamera request;
    request.set_zoom(4);
    request.mutable_position()->set_z(8);
    const auto moved = moved_camera(core::Camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}}, request);
    EXPECT_NEAR(moved.position.z, 2, close);
}

// The field a refusal names, or a failure when the move was accepted.
std::string refused_field(const core::Camera& camera, const v1::SetCamera& request) {
    try {
        moved_camera(camera, request);
    } catch (const CameraInvalid& e) {
        EXPECT_THAT(e.what(), ::testing::StartsWith(e.field()));
        return e.field();
    }
    ADD_FAILURE() << "accepted: " << request.ShortDebugString();
    return {};
}

TEST(Session, CameraThatIsNoCameraIsRefusedNamingTheField) {
    const core::Camera camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}};
    v1::SetCamera zero;
    zero.set_zoom(0);
    EXPECT_EQ(refused_field(camera, zero), "zoom");
    v1::SetCamera along;
    along.mutable_view_up()->set_z(1);
    EXPECT_EQ(refused_field(camera, along), "view_up");
    v1::SetCamera on_focus;
    on_focus.mutable_position();
    EXPECT_EQ(refused_field(camera, on_focus), "position");
    v1::SetCamera not_finite;
    not_finite.mutable_focal_point()->set_x(std::numeric_limits<double>::quiet_NaN());
    EXPECT_EQ(refused_field(camera, not_finite), "focal_point");
    v1::SetCamera turn;
    turn.set_azimuth(std::numeric_limits<double>::infinity());
    EXPECT_EQ(refused_field(camera, turn), "azimuth");
}

// A zoom of 1e-300 once put the camera 1e300 away, which overflowed the
// renderer's matrices at the next frame and failed the session.
TEST(Session, CameraZoomIsBoundedPerMoveAndInDistance) {
    const core::Camera camera{{0, 0, 2}, {0, 0, 0}, {0, 1, 0}};
    v1::SetCamera far;
    far.set_zoom(1e-300);
    EXPECT_EQ(refused_field(camera, far), "zoom");
    v1::SetCamera near;
    near.set_zoom(1e300);
    EXPECT_EQ(refused_field(camera, near), "zoom");
    // Each within a move's bound, but the sum beyond the farthest distance.
    v1::SetCamera out;
    out.set_zoom(1 / max_zoom_factor);
    core::Camera moved = moved_camera(camera, out);
    EXPECT_NEAR(moved.position.z, 2 * max_zoom_factor, 1e-3);
    EXPECT_EQ(refused_field(moved, out), "zoom");
    v1::SetCamera placed;
    placed.mutable_position()->set_z(2 * max_camera_distance);
    EXPECT_EQ(refused_field(camera, placed), "position");
}

}  // namespace
}  // namespace tessera::server
