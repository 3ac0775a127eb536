// A session's framerate equalizer: under DPlex, the next frame goes no
// sooner than the children's measured time per frame, plus Equalizer's
// margin, after the last one went; nothing is held back before a frame
// is measured, nor in a session without one.
#include <gtest/gtest.h>

#include <chrono>

#include "session_fixture.hpp"
#include "tessera/core/framerate_equalizer.hpp"

namespace tessera::server {
namespace {

using namespace fixture;
using namespace std::chrono_literals;

// A report of `frame` from `agent` whose channel drew for `seconds`.
v1::FrameReport drew(std::uint64_t frame, const std::string& agent, const std::string& channel,
                     double seconds) {
    v1::FrameReport r = report_of(frame, agent);
    auto* task = r.add_tasks();
    task->set_channel(channel);
    task->set_task(1);  // clear, then draw
    task->set_kind("draw");
    task->set_seconds(seconds);
    return r;
}

TEST(SessionPace, DPlexFramesGoAtTheMeasuredRate) {
    Session session = make_session("DPlex-2.eqc", 1, true, 2);
    start_all(session);
    const TimePoint t0 = TimePoint{} + 1h;
    // Nothing measured: as fast as the latency window lets frames go.
    EXPECT_EQ(session.paced_until(), std::nullopt);
    ASSERT_TRUE(session.wants_frame(t0));
    session.issue(t0);  // frame 0, channel1's turn
    ASSERT_TRUE(session.wants_frame(t0));
    session.issue(t0);  // frame 1, channel2's
    EXPECT_FALSE(session.wants_frame(t0)) << "latency 1: two frames under way at most";

    // Frame 0 drew 20 ms: one frame of two in turn, 10 ms a frame.
    session.report("a0", drew(0, "a0", "channel1", .020), t0 + 20ms);
    ASSERT_TRUE(session.report("a1", report_of(0, "a1"), t0 + 20ms));
    const auto paced = session.paced_until();
    ASSERT_TRUE(paced);
    const auto period = std::chrono::duration<double>(.010 * core::framerate_slowdown);
    EXPECT_NEAR(std::chrono::duration<double>(*paced - t0).count(), period.count(), 1e-6);
    EXPECT_FALSE(session.wants_frame(t0 + 5ms)) << "before the pace lets it";
    EXPECT_TRUE(session.wants_frame(t0 + 11ms));
}

TEST(SessionPace, ASessionWithoutAFramerateEqualizerIsNotPaced) {
    Session session = make_session("2D-2.eqc", 1, true, 2);
    start_all(session);
    const TimePoint t0 = TimePoint{} + 1h;
    session.issue(t0);
    session.report("a0", drew(0, "a0", "channel1", .020), t0 + 20ms);
    session.report("a1", drew(0, "a1", "channel2", .020), t0 + 20ms);
    EXPECT_EQ(session.paced_until(), std::nullopt);
    EXPECT_TRUE(session.wants_frame(t0 + 20ms));
}

}  // namespace
}  // namespace tessera::server
