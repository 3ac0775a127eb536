// A session's view equalizers: after a measured frame of configs/
// wall-2-view.eqc whose left segment costs three times the right one, the
// next frame is planned with the usage they decide (the right segment on
// its own pipe alone), and its splits with it.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "session_fixture.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::server {
namespace {

using namespace fixture;
using namespace std::chrono_literals;

int draws(const std::map<std::string, v1::FrameTasks>& tasks) {
    int n = 0;
    for (const auto& [agent, t] : tasks) {
        for (const auto& channel : t.plan().channels()) {
            for (const auto& task : channel.tasks()) n += task.kind() == v1::TASK_DRAW;
        }
    }
    return n;
}

// Every task of the agent's part of the plan, the draws taking `left` s in
// the left segment and `right` s in the right one.
v1::FrameReport measured(const v1::FrameTasks& tasks, const std::string& agent, double left,
                         double right) {
    v1::FrameReport r = report_of(tasks.plan().frame(), agent);
    const core::FramePlan plan = core::from_proto(tasks.plan());
    for (const auto& channel : plan.channels) {
        for (std::size_t t = 0; t < channel.tasks.size(); ++t) {
            const core::PlanTask& task = channel.tasks[t];
            auto* out = r.add_tasks();
            out->set_channel(channel.channel);
            out->set_task(std::uint32_t(t));
            out->set_compound(task.compound);
            out->set_kind(task.kind == core::TaskKind::draw ? "draw" : "clear");
            const bool in_left = core::compound_within(task.compound, "0/0");
            out->set_seconds(task.kind == core::TaskKind::draw ? (in_left ? left : right) : 0);
        }
    }
    return r;
}

TEST(SessionUsage, TheNextFrameIsPlannedWithTheViewEqualizersUsage) {
    Session session = make_session("wall-2-view.eqc", 0, true, 2);
    start_all(session);
    const TimePoint t0 = TimePoint{} + 1h;
    ASSERT_TRUE(session.wants_frame(t0));
    const auto first = session.issue(t0);
    EXPECT_EQ(draws(first), 4) << "every leaf draws until the views are measured";
    for (const auto& [agent, tasks] : first) {
        session.report(agent, measured(tasks, agent, .030, .010), t0 + 30ms);
    }
    ASSERT_TRUE(session.wants_frame(t0 + 30ms));
    const auto second = session.issue(t0 + 30ms);
    EXPECT_EQ(draws(second), 3) << "the light segment keeps to its own pipe";
    ASSERT_FALSE(session.history().empty());
    const auto& usage = session.history().back().usage();
    EXPECT_EQ(usage.at("0/1/1"), 0) << "the statistics show the usage";
    EXPECT_GT(usage.at("0/0/1"), 0);
}

}  // namespace
}  // namespace tessera::server
