// Looking a plan's tasks up, for the tests that read plans channel by
// channel (planner_test.cpp, dplex_test.cpp).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/frame_plan.hpp"

namespace tessera::core::plan_tasks {

// The kinds of a channel's tasks, in the order it runs them.
inline std::vector<TaskKind> kinds(const ChannelPlan& c) {
    std::vector<TaskKind> out;
    for (const PlanTask& task : c.tasks) out.push_back(task.kind);
    return out;
}

// The channel's first task of `kind`; throws when it has none.
inline const PlanTask& first(const ChannelPlan& c, TaskKind kind) {
    for (const PlanTask& task : c.tasks) {
        if (task.kind == kind) return task;
    }
    throw std::runtime_error("no such task on " + c.channel);
}

}  // namespace tessera::core::plan_tasks
