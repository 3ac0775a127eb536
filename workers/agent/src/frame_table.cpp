#include "frame_table.hpp"

#include <algorithm>
#include <utility>

namespace tessera::agent {

std::shared_ptr<FrameState> FrameTable::open(std::uint64_t frame) {
    std::lock_guard lock(mutex_);
    if (frame < finished_below_) return nullptr;
    auto& state = frames_[frame];
    if (!state) state = std::make_shared<FrameState>();
    return state;
}

std::shared_ptr<const Frame> FrameTable::work_or_keep(FrameState& state,
                                                      transport::FrameMessage& part) {
    std::lock_guard lock(mutex_);
    if (!state.work) state.early.push_back(std::move(part));
    return state.work;
}

std::vector<transport::FrameMessage> FrameTable::start(FrameState& state,
                                                       std::shared_ptr<const Frame> work) {
    std::lock_guard lock(mutex_);
    state.work = std::move(work);
    return std::exchange(state.early, {});
}

void FrameTable::account(FrameState& state, double decompress_seconds, std::uint64_t bytes) {
    std::lock_guard lock(mutex_);
    state.decompress_seconds += decompress_seconds;
    state.bytes_received += bytes;
}

Received FrameTable::finish(std::uint64_t frame) {
    std::lock_guard lock(mutex_);
    Received received;
    if (const auto found = frames_.find(frame); found != frames_.end()) {
        received = {found->second->decompress_seconds, found->second->bytes_received};
    }
    frames_.erase(frames_.begin(), frames_.upper_bound(frame));
    finished_below_ = std::max(finished_below_, frame + 1);
    return received;
}

void FrameTable::fail_all(const std::string& reason) {
    std::lock_guard lock(mutex_);
    for (auto& [frame, state] : frames_) state->exchange.fail(reason);
}

}  // namespace tessera::agent
