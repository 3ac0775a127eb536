// The readable form of a FramePlan, as `tessera plan` prints it: one line
// per destination, one block per channel, one line per task.
#pragma once

#include <string>

#include "tessera/core/frame_plan.hpp"

namespace tessera::core {

std::string frame_plan_text(const FramePlan& plan);

}  // namespace tessera::core
