// The JSON form of a FramePlan, as `tessera plan --json` prints it:
// {"frame":N,"destinations":[…],"channels":[{"channel","node","pipe",
// "window","window_size","tasks":[{"task","pixel_viewport",
// "destination_viewport","frustum","view_matrix","range","eye","buffers",
// "output_frame","input_frames":[{"name","from","op","order"}],…}]}],
// "swap_barriers":[[channel, …]]}.
#pragma once

#include <string>

#include "tessera/core/frame_plan.hpp"

namespace tessera::core {

// `indent` < 0: one line; otherwise pretty-printed with that many spaces.
std::string frame_plan_json(const FramePlan& plan, int indent = -1);

const char* task_name(TaskKind kind);
const char* op_name(CompositeOp op);
const char* eye_name(Eye eye);

}  // namespace tessera::core
