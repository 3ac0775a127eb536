#include "task_times.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "number_text.hpp"

namespace tessera::core::detail {

void check_task_times(const FramePlan& plan, std::span<const TaskTime> times, const char* who) {
    for (const TaskTime& time : times) {
        if (time.channel >= plan.channels.size() ||
            time.task >= plan.channels[time.channel].tasks.size()) {
            throw std::invalid_argument(
                std::string(who) + ": a time for task " + std::to_string(time.task) +
                " of channel " + std::to_string(time.channel) + ", which the plan does not have");
        }
        if (!std::isfinite(time.time) || time.time < 0) {
            throw std::invalid_argument(std::string(who) + ": task time " + number_text(time.time) +
                                        " s: expected 0 or more");
        }
    }
}

}  // namespace tessera::core::detail
