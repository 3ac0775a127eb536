// A session through a lost agent: what happened, said in its events, and
// its placement again (session.hpp: lost, replace, events).
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <google/protobuf/util/time_util.h>

#include <stdexcept>
#include <utility>

#include "tessera/server/session.hpp"

namespace tessera::server {

void Session::record(v1::SessionEventKind kind, const std::string& node, const std::string& detail,
                     WallTime now) {
    v1::SessionEvent event;
    event.set_kind(kind);
    event.set_node(node);
    event.set_frame(next_frame_);
    *event.mutable_time() = to_timestamp(now);
    event.set_detail(detail);
    events_.push_back(std::move(event));
    while (events_.size() > max_events) events_.pop_front();
}

void Session::lost(const std::string& node, const std::string& why, WallTime now) {
    record(v1::SESSION_EVENT_KIND_AGENT_LOST, node, why, now);
}

void Session::crashed(const std::string& node, const std::string& why, WallTime now) {
    record(v1::SESSION_EVENT_KIND_CRASHED, node, why, now);
}

std::optional<Session::Overdue> Session::overdue(TimePoint now,
                                                 std::chrono::milliseconds timeout) const {
    if (state_ != v1::SESSION_STATE_RUNNING || under_way_.empty()) return std::nullopt;
    const auto& [number, frame] = *under_way_.begin();
    if (now - frame.issued <= timeout) return std::nullopt;
    Overdue out{number, {}};
    for (const auto& agent : agents()) {
        if (!frame.reported.contains(agent)) out.silent.push_back(agent);
    }
    // Every report in and the frame still under way waits on its final
    // images: the destinations' agents are the silent ones then.
    if (out.silent.empty()) out.silent = agents();
    return out;
}

void Session::timed_out(const std::string& node, const std::string& why, WallTime now) {
    record(v1::SESSION_EVENT_KIND_FRAME_TIMED_OUT, node, why, now);
}

std::string Session::restart(Placement placement) {
    if (state_ != v1::SESSION_STATE_STARTING && state_ != v1::SESSION_STATE_RUNNING) {
        throw std::logic_error("session " + id_ +
                               ": only a starting or running session is "
                               "placed again, not one that ended");
    }
    placement_ = std::move(placement);
    place_channels();
    clients_.clear();
    // The requests of frames dropped are asked again: an on-demand frame
    // somebody waits for still comes.
    if (!setup_.request.continuous()) requested_ += under_way_.size();
    under_way_.clear();
    // The stopped render clients' segments are mapped no more: those
    // still held by a published image stay with it.
    final_memory_ = std::make_unique<transport::SharedMemoryReader>();
    state_ = v1::SESSION_STATE_STARTING;
    replaced_ = true;
    std::string where;
    for (const auto& p : placement_.pipes) {
        where += (where.empty() ? "" : ", ") + p.node + "/" + p.pipe + " on '" + p.agent_name +
                 "' pipe " + std::to_string(p.pipe_index);
    }
    return where;
}

void Session::replace(const std::string& node, Placement placement, WallTime now) {
    const std::string where = restart(std::move(placement));
    record(v1::SESSION_EVENT_KIND_REPLACED, node, "placed again: " + where, now);
}

void Session::warn_of_handover(WallTime now) {
    if (!until_ || warned_until_ == until_) return;
    warned_until_ = until_;
    const auto left = std::chrono::duration_cast<std::chrono::seconds>(*until_ - now);
    record(v1::SESSION_EVENT_KIND_HANDOVER_DUE, "",
           fmt::format("its pipes go to a reservation at {:%FT%TZ}, in {} s: it will be placed "
                       "again elsewhere or end",
                       std::chrono::floor<std::chrono::seconds>(*until_), left.count()),
           now);
}

void Session::hand_over(const std::string& reservation, Placement placement, WallTime now) {
    const std::string where = restart(std::move(placement));
    record(v1::SESSION_EVENT_KIND_REPLACED, "",
           "its pipes handed over to reservation " + reservation + "; placed again: " + where, now);
}

void Session::degrade(const std::string& node, SessionSetup setup, Placement placement,
                      const std::vector<std::string>& changes, WallTime now) {
    if (setup.config.configs.empty()) {
        throw std::invalid_argument("session " + id_ + ": a degraded setup without a config");
    }
    // The camera goes on from where it was moved, not from the request's.
    setup.camera = setup_.camera;
    const SessionSetup before = std::exchange(setup_, std::move(setup));
    // The equalizers' splits and measurements were of the compound before.
    splits_.clear();
    load_history_.clear();
    auto framerate =
        std::exchange(framerate_, core::framerate_equalizers(setup_.config.configs.front()));
    try {
        std::string detail;
        for (const auto& change : changes) detail += change + "; ";
        detail += "on " + restart(std::move(placement));
        record(v1::SESSION_EVENT_KIND_DEGRADED, node, detail, now);
    } catch (...) {
        setup_ = before;
        framerate_ = std::move(framerate);
        throw;
    }
}

}  // namespace tessera::server
