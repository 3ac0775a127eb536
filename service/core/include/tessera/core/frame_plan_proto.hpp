// The wire form of a FramePlan (api/tessera/v1/frame_plan.proto): what the
// server sends a render client. Reading one back checks what the types
// cannot: known enum values, 16 view matrix entries, non-negative sizes,
// destination indices that exist.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/core/frame_plan.hpp"
#include "tessera/v1/frame_plan.pb.h"

namespace tessera::core {

// A message that is no valid plan; what() names the field path and what it
// holds.
class PlanMessageError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// Per channel and readback task index, the channels that take its output
// frame: what a producer needs to send a frame straight to its consumers.
using Consumers = std::map<std::pair<std::string, std::size_t>, std::vector<std::string>>;

// For every readback task of `plan`, the channels whose assemble tasks name
// its output frame, in plan order.
Consumers frame_consumers(const FramePlan& plan);

// The plan's destinations and the channels `keep` accepts, each readback
// with its consumers. Swap barriers stay with the server.
template <class Keep>
v1::FramePlan to_proto(const FramePlan& plan, const Consumers& consumers, Keep keep);
v1::FramePlan to_proto(const FramePlan& plan, const Consumers& consumers);

// The plan, and per channel and readback task its consumers. Throws
// PlanMessageError.
FramePlan from_proto(const v1::FramePlan& message, Consumers* consumers = nullptr);

namespace detail {
v1::ChannelPlan to_proto(const ChannelPlan& channel, const Consumers& consumers);
void add_destinations(const FramePlan& plan, v1::FramePlan& message);
}  // namespace detail

template <class Keep>
v1::FramePlan to_proto(const FramePlan& plan, const Consumers& consumers, Keep keep) {
    v1::FramePlan message;
    message.set_frame(plan.frame);
    message.set_interactive(plan.interactive);
    detail::add_destinations(plan, message);
    for (const ChannelPlan& channel : plan.channels) {
        if (keep(channel)) *message.add_channels() = detail::to_proto(channel, consumers);
    }
    return message;
}

}  // namespace tessera::core
