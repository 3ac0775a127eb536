// The frames a render client has under way, shared by its inbox thread
// (which files peers' frame parts under them) and its frame thread (which
// runs them in order and ends them). The table's mutex owns the map and
// each frame's bookkeeping; a frame's exchange has a lock of its own.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tessera/core/frame_plan.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/render/frame_exchange.hpp"
#include "tessera/transport/frame_transfer.hpp"

namespace tessera::agent {

// A frame's tasks as the server sent them.
struct Frame {
    core::FramePlan plan;
    core::Consumers consumers;
};

// One frame's exchange and what receiving its input frames cost.
struct FrameState {
    render::FrameExchange exchange;

private:
    friend class FrameTable;
    double decompress_seconds = 0;
    std::uint64_t bytes_received = 0;
    // Frames from peers that came before this client had the frame's tasks.
    std::vector<transport::FrameMessage> early;
    std::shared_ptr<const Frame> work;  // set once the frame thread has it
};

// What a frame's input frames cost this client, summed at its end.
struct Received {
    double decompress_seconds = 0;
    std::uint64_t bytes = 0;
};

class FrameTable {
public:
    // The frame's state, made at its first mention; none once the frame is
    // done, and a late part is then dropped.
    std::shared_ptr<FrameState> open(std::uint64_t frame);

    // The tasks of the part's frame; none while the frame thread does not
    // have them yet, and the part is then kept for it.
    std::shared_ptr<const Frame> work_or_keep(FrameState& state, transport::FrameMessage& part);

    // The frame thread has the frame's tasks: the parts kept for it.
    std::vector<transport::FrameMessage> start(FrameState& state,
                                               std::shared_ptr<const Frame> work);

    void account(FrameState& state, double decompress_seconds, std::uint64_t bytes);

    // Ends `frame` and every one before it; what its inputs cost.
    Received finish(std::uint64_t frame);

    // Gives up every frame under way: their exchanges fail with `reason`.
    void fail_all(const std::string& reason);

private:
    std::mutex mutex_;
    std::map<std::uint64_t, std::shared_ptr<FrameState>> frames_;
    std::uint64_t finished_below_ = 0;
};

}  // namespace tessera::agent
