// Frame routing: how an output frame is composited into the compound that
// takes it as input, and in which order the inputs of one assemble go.
#pragma once

#include <optional>
#include <vector>

#include "tessera/core/frame_plan.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

// Tile when producer and consumer cover the same data (2D, eye passes);
// otherwise the partial images are merged: by depth when the frame carries
// depth, by blending back to front when it carries colour only.
CompositeOp composite_op(const Range& produced, const Range& consumed, BufferMask frame_buffers);

// One input of an assemble before ordering: the frame and the data range
// its producer drew.
struct RoutedInput {
    FrameInput input;
    Range range;
};

// Sets `order` and sorts: tile and depth inputs first, in the order the
// config lists them; then the alpha inputs back to front as seen from
// `eye` (world coordinates), the slab farthest from the eye along the data
// axis first. `held`, where the consuming channel's pixels hold a slab of
// the blend, is sorted with the alpha inputs and its order left free: the
// channel's own pixels take the lowest order no input has.
std::vector<FrameInput> order_inputs(std::vector<RoutedInput> inputs, const DataLayout& data,
                                     const Vec3& eye, std::optional<Range> held = std::nullopt);

}  // namespace tessera::core
