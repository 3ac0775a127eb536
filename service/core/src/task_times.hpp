// The check both the framerate and the view equalizer make of a frame's
// measured times before reading them.
#pragma once

#include <span>

#include "tessera/core/frame_plan.hpp"
#include "tessera/core/load_equalizer.hpp"

namespace tessera::core::detail {

// Throws std::invalid_argument, naming `who`, for a time of a task `plan`
// does not have, or one below zero or not finite.
void check_task_times(const FramePlan& plan, std::span<const TaskTime> times, const char* who);

}  // namespace tessera::core::detail
